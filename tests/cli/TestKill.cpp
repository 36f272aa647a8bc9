// Interrupted and concurrent runs. SIGKILL at seeded random moments (and once while the output is
// written) leaves the previous output byte for byte, or the new one complete, and the next run
// succeeds and leaves no temporary; SIGINT, SIGTERM and SIGHUP during the write remove the
// temporary; two commands writing the same output leave one complete file. Other moments:
// --gtest_random_seed=N.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/learn/ForestFile.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// The inputs every test reads (a sample, its fusion, dabs, their labelling), made once per process.
const fs::path& inputs()
{
    static const struct Inputs {
        fs::path dir = fs::temp_directory_path() / ("vdbpaint-kill-inputs-" + std::to_string(::getpid()));
        Inputs()
        {
            fs::create_directories(dir);
            for (const char* args : {"sample -o seq --frames 8 --size 160x120", "fuse seq --labels --voxel 0.03 -o scene.vdb",
                                     "simulate-strokes scene.vdb --per-points 100 -o dabs.strokes",
                                     "label scene.vdb --strokes dabs.strokes -o labelled.vdb"})
                EXPECT_EQ(runCli(dir, args, "inputs").rc, 0) << args;
        }
        ~Inputs() { fs::remove_all(dir); }
    } in;
    return in.dir;
}

std::string input(const char* name) { return quote(inputs() / name); }

/// A shell command run in the background with the default signal actions; its pid is the
/// command's (sh execs it). The destructor kills and reaps it if it still runs.
class Background {
public:
    Background(const fs::path& cwd, const std::string& command)
    {
        const std::string script = "cd " + quote(cwd) + " && exec " + command + " >>" + quote(cwd / "background.log") + " 2>&1";
        mPid = ::fork();
        if (mPid == 0) {
            for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);
            ::execl("/bin/sh", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
    }
    ~Background()
    {
        if (!finished()) ::kill(mPid, SIGKILL);
        wait();
    }
    pid_t pid() const { return mPid; }
    bool finished()
    {
        mDone = mDone || ::waitpid(mPid, &mStatus, WNOHANG) == mPid;
        return mDone;
    }
    /// The wait status (waitpid).
    int wait()
    {
        if (!mDone) ::waitpid(mPid, &mStatus, 0);
        mDone = true;
        return mStatus;
    }

private:
    pid_t mPid = -1;
    int mStatus = -1;
    bool mDone = false;
};

/// A command that writes @a outputs in its folder. For the viewer, the pid of the process that
/// writes is in viewer.pid (xvfb-run starts it).
struct Writer {
    std::string command;
    std::vector<std::string> outputs;
    bool viaXvfb = false;
};

/// The pid that writes the outputs of @a w, run as @a bg in @a dir; -1 if it ended before telling.
pid_t writerPid(const fs::path& dir, const Writer& w, Background& bg)
{
    if (!w.viaXvfb) return bg.pid();
    while (!fs::exists(dir / "viewer.pid") || readText(dir / "viewer.pid").empty()) {
        if (bg.finished()) return -1;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return std::stoi(readText(dir / "viewer.pid"));
}

/// Whether @a file is complete: its reader accepts it.
bool loads(const fs::path& file)
{
    try {
        if (file.extension() == ".vdb") readVdb(file);
        else if (file.extension() == ".forest") loadForest(file);
        else readPly(file);
        return true;
    } catch (const std::exception& e) {
        ADD_FAILURE() << file << ": " << e.what();
        return false;
    }
}

/// The contents of the outputs of @a w in @a dir.
std::vector<std::string> contents(const fs::path& dir, const Writer& w)
{
    std::vector<std::string> bytes;
    for (const std::string& o : w.outputs) bytes.push_back(readText(dir / o));
    return bytes;
}

/// Each output is as before (byte for byte) or a complete new file.
void expectIntactOrComplete(const fs::path& dir, const Writer& w, const std::vector<std::string>& before)
{
    for (size_t i = 0; i < w.outputs.size(); ++i)
        if (readText(dir / w.outputs[i]) != before[i]) {
            EXPECT_TRUE(loads(dir / w.outputs[i])) << w.outputs[i] << " changed and is incomplete";
        }
}

/// Starts @a w in @a dir and sends @a sig to its writer once @a when (given the writer's pid)
/// returns true; false from @a when means the moment passed. Returns the wait status.
int interrupt(const fs::path& dir, const Writer& w, int sig, const std::function<bool(pid_t, Background&)>& when)
{
    fs::remove(dir / "viewer.pid");
    Background bg(dir, w.command);
    const pid_t pid = writerPid(dir, w, bg);
    if (pid > 0 && when(pid, bg)) ::kill(pid, sig);
    return bg.wait();
}

/// Waits until the writer @a pid (run by @a bg) has a temporary of @a output in @a dir: false if
/// it ended first.
bool awaitTemporary(const fs::path& dir, const std::string& output, pid_t pid, Background& bg)
{
    const fs::path o(output);
    const fs::path tmp = dir / (o.stem().string() + ".tmp-" + std::to_string(pid) + o.extension().string());
    while (!fs::exists(tmp)) {
        if (bg.finished() || ::kill(pid, 0) != 0) return false;
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    return true;
}

/// Sends @a sig to @a w's writer as soon as the temporary of its first output appears, up to
/// three times until that catches the write. Returns the wait status of the run caught (-1 if
/// none); @a before receives the outputs as they were before it.
int signalDuringTheWrite(const fs::path& dir, const Writer& w, int sig, std::vector<std::string>& before)
{
    for (int attempt = 0; attempt < 3; ++attempt) {
        before = contents(dir, w);
        bool caught = false;
        const int status = interrupt(dir, w, sig, [&](pid_t pid, Background& bg) { return caught = awaitTemporary(dir, w.outputs[0], pid, bg); });
        if (caught) return status;
    }
    return -1;
}

/// Runs @a w to completion (the previous outputs) and returns how long it took.
Clock::duration runOnce(const fs::path& dir, const Writer& w)
{
    const Clock::time_point start = Clock::now();
    fs::remove(dir / "viewer.pid");
    Background bg(dir, w.command);
    const int status = bg.wait();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << w.command << "\n" << readText(dir / "background.log");
    for (const std::string& o : w.outputs) EXPECT_TRUE(loads(dir / o)) << o;
    return Clock::now() - start;
}

/// SIGKILL at @a kills moments drawn from [0, runtime of a first run] and once during the write:
/// each leaves the outputs intact or complete; a later run succeeds and leaves no temporary.
void expectKillsKeepTheOutputs(const fs::path& dir, const Writer& w, int kills = 2)
{
    SCOPED_TRACE(w.command);
    const auto runtime = std::chrono::duration_cast<std::chrono::microseconds>(runOnce(dir, w));
    std::seed_seq seed{::testing::UnitTest::GetInstance()->random_seed(), int(std::hash<std::string>()(w.command))};
    std::mt19937 rng(seed);
    for (int k = 0; k < kills; ++k) {
        const std::chrono::microseconds delay(std::uniform_int_distribution<long>(0, runtime.count())(rng));
        SCOPED_TRACE("SIGKILL after " + std::to_string(delay.count() / 1000) + " ms");
        const std::vector<std::string> before = contents(dir, w);
        interrupt(dir, w, SIGKILL, [&](pid_t, Background&) {
            std::this_thread::sleep_for(delay);
            return true;
        });
        expectIntactOrComplete(dir, w, before);
    }
    std::vector<std::string> before;
    ASSERT_NE(signalDuringTheWrite(dir, w, SIGKILL, before), -1) << "no SIGKILL caught the write";
    expectIntactOrComplete(dir, w, before);
    const size_t left = temporariesIn(dir);
    // The temporary a kill leaves has a dead pid in its name: the next run removes it.
    runOnce(dir, w);
    EXPECT_GT(left, 0u);
    EXPECT_EQ(temporariesIn(dir), 0u);
}

Writer cli(const std::string& args, std::vector<std::string> outputs) { return {quote(cliPath()) + " " + args, std::move(outputs)}; }

} // namespace

TEST(Kill, FuseKeepsThePreviousOutput)
{
    TempDir tmp;
    expectKillsKeepTheOutputs(tmp.path, cli("fuse " + input("seq") + " --labels --voxel 0.03 -o scene.vdb", {"scene.vdb"}));
}

TEST(Kill, LabelKeepsThePreviousOutput)
{
    TempDir tmp;
    expectKillsKeepTheOutputs(tmp.path, cli("label " + input("scene.vdb") + " --strokes " + input("dabs.strokes") + " -o labelled.vdb",
                                            {"labelled.vdb"}));
}

TEST(Kill, TrainKeepsThePreviousOutput)
{
    TempDir tmp;
    expectKillsKeepTheOutputs(tmp.path,
                              cli("train " + input("labelled.vdb") + " --trees 2 --epochs 4 --per-class 500 --seed 3 -o m.forest", {"m.forest"}));
}

TEST(Kill, ExportKeepsThePreviousOutputs)
{
    TempDir tmp;
    expectKillsKeepTheOutputs(tmp.path, cli("export " + input("labelled.vdb") + " --vdb dcc.vdb --mesh mesh.ply", {"dcc.vdb", "mesh.ply"}));
}

TEST(Kill, ViewerSaveKeepsThePreviousOutput)
{
    if (viewerPath().empty()) GTEST_SKIP() << "built without the viewer";
    TempDir tmp;
    writeText(tmp.path / "events.txt", "class 1\npaint 160 120\nkey ctrl+s\nclass 2\npaint 100 100\nkey ctrl+s\n");
    const std::string viewer = "echo \\$\\$ >viewer.pid && exec " + quote(viewerPath()) + " " + input("labelled.vdb") +
                               " --size 320x240 --events events.txt --save painted.vdb";
    expectKillsKeepTheOutputs(tmp.path, {"xvfb-run -a sh -c \"" + viewer + "\"", {"painted.vdb"}, true});
}

TEST(Kill, SignalsDuringTheWriteRemoveTheTemporary)
{
    TempDir tmp;
    const Writer fuse = cli("fuse " + input("seq") + " --labels --voxel 0.03 -o scene.vdb", {"scene.vdb"});
    runOnce(tmp.path, fuse);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        SCOPED_TRACE(strsignal(sig));
        std::vector<std::string> before;
        const int status = signalDuringTheWrite(tmp.path, fuse, sig, before);
        ASSERT_NE(status, -1) << "the write was never caught";
        // Killed by the signal, so a shell sees 128 + its number (130, 143, 129).
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << status;
        EXPECT_EQ(temporariesIn(tmp.path), 0u);
        EXPECT_TRUE(contents(tmp.path, fuse) == before) << "scene.vdb changed";
    }
}

TEST(Kill, TwoWritersOfOneOutputLeaveOneCompleteFile)
{
    TempDir tmp;
    const std::string fuse = "fuse " + input("seq") + " --labels -o scene.vdb --voxel ";
    {
        Background a(tmp.path, quote(cliPath()) + " " + fuse + "0.03"), b(tmp.path, quote(cliPath()) + " " + fuse + "0.04");
        for (Background* bg : {&a, &b}) {
            const int status = bg->wait();
            EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << readText(tmp.path / "background.log");
        }
    }
    const Scene scene = Scene::load(tmp.path / "scene.vdb");
    EXPECT_TRUE(std::abs(scene.voxelSize() - 0.03) < 1e-9 || std::abs(scene.voxelSize() - 0.04) < 1e-9) << scene.voxelSize();
    EXPECT_EQ(temporariesIn(tmp.path), 0u);
}
