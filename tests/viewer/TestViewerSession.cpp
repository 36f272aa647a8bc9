// The viewer's session log under Xvfb: `vdbpaint label` on the log of a scripted session gives
// the viewer's user labels voxel for voxel; a viewer killed with SIGKILL recovers every stroke
// logged when the volume reopens; --replay gives the saved labels at its end and the state after
// event k at k; a damaged line is named with file and line, and the lines before it count.
#include "ViewerRunner.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <thread>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// Strokes, an erase, undo and redo, a class added by name and painted, the snap brush.
const char* kSession = "class 1\npaint 60 100 100 110 140 120\nclass 2\npaint 200 80 240 90\nerase 80 104 100 110\n"
                       "key ctrl+z\nkey ctrl+y\npaint 180 180 220 200\nkey ctrl+z\nkey ctrl+n\ntype chair\nkey Return\n"
                       "paint 250 150 270 160\nkey b\npaint 120 200\nkey b\n";

using UserLabels = std::map<std::array<int, 3>, int32_t>;

UserLabels userLabels(const fs::path& volume)
{
    const Scene scene = Scene::load(volume);
    UserLabels out;
    if (scene.userLabel)
        for (auto it = scene.userLabel->cbeginValueOn(); it; ++it)
            out[{it.getCoord().x(), it.getCoord().y(), it.getCoord().z()}] = *it;
    return out;
}

/// `vdbpaint label VOLUME --strokes LOG`'s user labels.
UserLabels labelled(const fs::path& dir, const std::string& log, const std::string& volume = "slab.vdb")
{
    const CliResult r = runCli(dir, "label " + volume + " --strokes " + log + " -o " + log + ".vdb");
    EXPECT_EQ(r.rc, 0) << r.all();
    return userLabels(dir / (log + ".vdb"));
}

/// The first @a lines lines of @a text.
std::string firstLines(const std::string& text, size_t lines)
{
    std::istringstream in(text);
    std::string out;
    std::string line;
    for (size_t i = 0; i < lines && std::getline(in, line); ++i) out += line + "\n";
    return out;
}

/// The line number (from 1) where event @a k + 1 of a session log begins (a drag and the brush
/// lines after it are one event; every other line is one); past the end, the line count + 1.
size_t eventStart(const std::string& log, size_t k)
{
    std::istringstream in(log);
    size_t number = 0, events = 0;
    bool inDrag = false;
    for (std::string line; std::getline(in, line);) {
        ++number;
        std::istringstream fields(line);
        std::string keyword;
        fields >> keyword;
        if (keyword.empty() || keyword[0] == '#') continue;
        if (keyword[0] == '@') fields >> keyword;
        const bool brush = keyword == "paint" || keyword == "erase" || keyword == "segments";
        if (inDrag && brush) continue;
        inDrag = keyword == "drag";
        if (events++ == k) return number;
    }
    return number + 1;
}

/// Kills the viewer whose pid @a file holds when the test ends early (a failed assertion).
struct KillOnExit {
    fs::path file;
    ~KillOnExit()
    {
        const std::string pid = readText(file);
        if (!pid.empty()) ::kill(std::stoi(pid), SIGKILL);
    }
};

} // namespace

TEST(ViewerSession, LabelOnTheLogOfAScriptedSessionGivesTheViewersUserLabelsVoxelForVoxel)
{
    TempDir dir;
    // A save mid-session, then an undo of a step made before it.
    const CliResult r = runOnSlab(dir.path, std::string(kSession) + "key ctrl+s\nkey ctrl+z\nclass 1\npaint 60 200 80 210\n", "--save painted.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    const std::string log = readText(dir.path / "slab.vdb.session");
    for (const char* line : {" drag ", " erase ", " undo\n", " redo\n", " class 3 chair ", " paint 3 ", " segments 3 ", " save ", " labels ",
                             " quit\n"})
        EXPECT_NE(log.find(line), std::string::npos) << "no '" << line << "' in the log:\n" << log;
    const UserLabels painted = userLabels(dir.path / "painted.vdb");
    std::set<int32_t> classes;
    for (const auto& [ijk, id] : painted) {
        classes.insert(id);
        EXPECT_LT(ijk[2], 2) << "the back face is out of the camera's view";
    }
    EXPECT_EQ(classes, (std::set<int32_t>{1, 2, 3}));
    EXPECT_EQ(labelled(dir.path, "slab.vdb.session"), painted);
    EXPECT_NE(Scene::load(dir.path / "slab.vdb.session.vdb").classes.find("chair"), nullptr);
}

TEST(ViewerSession, AViewerKilledMidSessionRecoversEveryStrokeLoggedWhenTheVolumeReopens)
{
    TempDir dir;
    slabScene().save(dir.path / "slab.vdb");
    slabScene().save(dir.path / "opened.vdb"); // the volume as the session opened it: ctrl+s saves over slab.vdb
    writePose(dir.path / "front.pose", slabPose());
    // A save, an undo of a step made before it, a stroke; then the viewer waits to be killed.
    writeText(dir.path / "events.txt",
              std::string("camera front.pose\n") + kSession + "key ctrl+s\nkey ctrl+z\nclass 1\npaint 150 60 170 60\nwait 60000\n");
    // The viewer's own pid (sh execs it), to kill it and not xvfb-run.
    writeText(dir.path / "viewer.sh", "echo $$ >viewer.pid\nexec " + quote(viewerPath()) + " slab.vdb --size 320x240 --events events.txt\n");
    const KillOnExit guard{dir.path / "viewer.pid"};
    ASSERT_EQ(run("cd " + quote(dir.path) + " && (xvfb-run -a sh viewer.sh >killed.out 2>&1 &)"), 0);
    const fs::path log = dir.path / "slab.vdb.session";
    const auto start = std::chrono::steady_clock::now();
    while (readText(log).find(" paint 1 ", readText(log).find(" labels ")) == std::string::npos) {
        ASSERT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(60)) << readText(dir.path / "killed.out");
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const pid_t pid = std::stoi(readText(dir.path / "viewer.pid"));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    while (::kill(pid, 0) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string logged = readText(log);
    EXPECT_EQ(logged.find(" quit\n"), std::string::npos) << "killed, it could not end the log";
    writeText(dir.path / "killed.session", logged);

    writeText(dir.path / "none.txt", "wait 10\n");
    const CliResult reopened = runViewer(dir.path, "slab.vdb --size 320x240 --events none.txt --save recovered.vdb");
    ASSERT_EQ(reopened.rc, 0) << reopened.out;
    EXPECT_NE(reopened.out.find("unsaved lines of slab.vdb.session"), std::string::npos) << reopened.out;
    const UserLabels recovered = userLabels(dir.path / "recovered.vdb");
    EXPECT_FALSE(recovered.empty());
    EXPECT_NE(recovered, userLabels(dir.path / "slab.vdb")) << "the lines after the save were replayed on it";
    EXPECT_EQ(recovered, labelled(dir.path, "killed.session", "opened.vdb")) << "every line logged before the kill";
    // The log goes on from the lines it recovered.
    EXPECT_EQ(readText(log).find(firstLines(logged, 3)), 0u);
}

TEST(ViewerSession, AReplayToTheEndGivesTheSavedLabelsAndSteppingToEventKTheStateAfterK)
{
    TempDir dir;
    ASSERT_EQ(runOnSlab(dir.path, kSession, "--save painted.vdb").rc, 0);
    const std::string log = readText(dir.path / "slab.vdb.session");
    writeText(dir.path / "session.log", log);

    writeText(dir.path / "end.txt", "seek end\n");
    const CliResult end = runViewer(dir.path, "slab.vdb --size 320x240 --replay session.log --events end.txt --save end.vdb");
    ASSERT_EQ(end.rc, 0) << end.out;
    EXPECT_EQ(userLabels(dir.path / "end.vdb"), userLabels(dir.path / "painted.vdb"));
    EXPECT_EQ(readText(dir.path / "slab.vdb.session"), log) << "a replay logs nothing";

    // Event 4: open, the first two drags, the erase.
    writeText(dir.path / "four.txt", "step\nstep\nstep\nseek 1\nstep 3\nscreenshot four.png\n");
    const CliResult four = runViewer(dir.path, "slab.vdb --size 320x240 --replay session.log --events four.txt --save four.vdb");
    ASSERT_EQ(four.rc, 0) << four.out;
    EXPECT_NE(four.out.find("replay: event 4 / "), std::string::npos) << four.out;
    EXPECT_NE(four.out.find(": erase"), std::string::npos) << four.out;
    writeText(dir.path / "four.log", firstLines(log, eventStart(log, 4) - 1));
    const UserLabels after = userLabels(dir.path / "four.vdb");
    EXPECT_EQ(after, labelled(dir.path, "four.log"));
    EXPECT_NE(after, userLabels(dir.path / "end.vdb"));
}

TEST(ViewerSession, ADamagedLineIsNamedWithFileAndLineAndTheLinesBeforeItAreReplayed)
{
    TempDir dir;
    ASSERT_EQ(runOnSlab(dir.path, kSession).rc, 0);
    const std::string log = readText(dir.path / "slab.vdb.session");
    // The line of the first erase gets a radius that is no number.
    const size_t erase = log.find(" erase ") + 7, line = size_t(std::count(log.begin(), log.begin() + long(erase), '\n')) + 1;
    std::string damaged = log;
    damaged.replace(erase, damaged.find(' ', erase) - erase, "x");
    writeText(dir.path / "damaged.log", damaged);
    writeText(dir.path / "before.log", firstLines(log, line - 1));
    const UserLabels before = labelled(dir.path, "before.log");
    EXPECT_FALSE(before.empty());
    const std::string where = "damaged.log:" + std::to_string(line) + ":";

    writeText(dir.path / "end.txt", "seek end\n");
    const CliResult replay = runViewer(dir.path, "slab.vdb --size 320x240 --replay damaged.log --events end.txt --save replayed.vdb");
    ASSERT_EQ(replay.rc, 0) << replay.out;
    EXPECT_NE(replay.out.find(where), std::string::npos) << replay.out;
    EXPECT_EQ(userLabels(dir.path / "replayed.vdb"), before);

    // Reopening the volume with it as its log recovers the lines before the damage.
    writeText(dir.path / "slab.vdb.session", damaged);
    writeText(dir.path / "none.txt", "wait 10\n");
    const CliResult recovered = runViewer(dir.path, "slab.vdb --size 320x240 --events none.txt --save recovered.vdb");
    ASSERT_EQ(recovered.rc, 0) << recovered.out;
    EXPECT_NE(recovered.out.find("slab.vdb.session:" + std::to_string(line) + ":"), std::string::npos) << recovered.out;
    EXPECT_EQ(userLabels(dir.path / "recovered.vdb"), before);

    const CliResult label = runCli(dir.path, "label slab.vdb --strokes damaged.log -o labelled.vdb");
    EXPECT_EQ(label.rc, 1);
    EXPECT_NE(label.err.find(where), std::string::npos) << label.all();
    EXPECT_FALSE(fs::exists(dir.path / "labelled.vdb"));
}
