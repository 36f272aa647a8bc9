// The viewer's session log without a window: what it writes, what reopening a volume recovers
// from it, and a replay's seek and step matching the lines applied one by one.
#include "../CliRunner.h"
#include "SessionFixtures.h"

#include "vdbpaint/session/SessionLog.h"
#include "vdbpaint/session/SessionReplay.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

StrokeLines logOf(const std::string& body)
{
    std::istringstream in(std::string(kSessionLogHeader) + "\n" + body);
    return parseStrokeLines(in, "log", slabScene().classes, ".");
}

/// The lines planRecovery would replay, formatted.
std::vector<std::string> replayed(const std::string& body, const fs::path& volume)
{
    std::vector<std::string> out;
    for (const Stroke& s : planRecovery(logOf(body), volume).replay) out.push_back(formatStroke(s));
    return out;
}

const std::string kPaint = "paint 1 0.03 -0.2 0 0\n", kErase = "erase 0.03 -0.2 0 0\n";

std::vector<std::string> user(const Scene& scene)
{
    std::vector<std::string> out;
    if (scene.userLabel)
        for (auto it = scene.userLabel->cbeginValueOn(); it; ++it) out.push_back(fmt::format("{} {} {} {}", it.getCoord().x(), it.getCoord().y(), it.getCoord().z(), *it));
    return out;
}

} // namespace

TEST(SessionLog, ReopeningRecoversWhatFollowsTheLastSaveOfTheVolume)
{
    TempDir dir;
    const fs::path volume = dir.path / "scene.vdb", other = dir.path / "other.vdb";
    writeText(volume, "");
    const std::string open = "open " + volume.string() + "\n";
    EXPECT_TRUE(replayed(open + kPaint + "quit\n", volume).empty()) << "the session ended";
    EXPECT_TRUE(replayed(open + kPaint + "save " + volume.string() + "\nmode train\n", volume).empty()) << "all saved";
    EXPECT_EQ(replayed(open + kPaint + "save " + volume.string() + "\n" + kErase, volume),
              (std::vector<std::string>{"erase 0.03 -0.2 0 0"}))
        << "after the save, on the saved volume";
    EXPECT_EQ(replayed(open + kPaint + "save " + other.string() + "\n" + kErase, volume).size(), 4u)
        << "saved elsewhere: everything, on the volume as it was opened";
    // A damaged line: the lines before it still count.
    const SessionRecovery damaged = planRecovery(logOf(open + kPaint + "paint 1 0.03 nope\n" + kErase), volume);
    EXPECT_EQ(damaged.replay.size(), 2u);
    EXPECT_EQ(damaged.carried.size(), 2u);
    EXPECT_NE(damaged.error.find("log:4:"), std::string::npos) << damaged.error;
}

TEST(SessionLog, EveryLineIsInTheFileAsSoonAsItIsAppendedAfterTheCarriedOnes)
{
    TempDir dir;
    const fs::path file = SessionLog::pathFor(dir.path / "scene.vdb");
    EXPECT_EQ(file.filename(), "scene.vdb.session");
    const std::vector<Stroke> carried = logOf("@2.5 " + kPaint).strokes;
    SessionLog log(file, dir.path / "scene.vdb", carried);
    Stroke undo;
    undo.kind = Stroke::Kind::Undo;
    ASSERT_TRUE(log.append(undo));
    // Read while the log is still open: nothing waits in a buffer.
    const StrokeLines back = readStrokeLines(file, slabScene().classes);
    EXPECT_TRUE(back.error.empty()) << back.error;
    ASSERT_EQ(back.strokes.size(), 3u);
    EXPECT_EQ(back.strokes[0].time, 2.5);
    EXPECT_EQ(back.strokes[1].kind, Stroke::Kind::Open);
    EXPECT_EQ(back.strokes[2].kind, Stroke::Kind::Undo);
    EXPECT_GE(back.strokes[2].time, 2.5) << "times go on from the carried lines";
    EXPECT_EQ(readText(file).rfind(kSessionLogHeader, 0), 0u);
}

TEST(SessionLog, AReplaySeeksAndStepsToTheStateAfterEachEvent)
{
    const std::string body = "paint 1 0.03 -0.2 0 0\npaint 2 0.03 0.2 0 0\nundo\nerase 0.05 -0.2 0 0\nclass 5 lamp 1 2 3\npaint 5 0.03 0 0.1 0\n";
    const std::vector<Stroke> strokes = logOf(body).strokes;
    // The state after each event, the lines applied one by one.
    std::vector<std::vector<std::string>> after;
    {
        PaintSession live(slabScene(), SessionParams{});
        after.push_back(user(live.scene()));
        for (const Stroke& s : strokes) {
            live.replay(s);
            after.push_back(user(live.scene()));
        }
    }
    PaintSession session(slabScene(), SessionParams{});
    SessionReplay replay(session, strokes);
    ASSERT_EQ(replay.eventCount(), strokes.size());
    for (const size_t k : {size_t(4), size_t(1), size_t(6), size_t(0), size_t(2)}) {
        replay.seek(k);
        EXPECT_EQ(replay.position(), k);
        EXPECT_EQ(user(session.scene()), after[k]) << "seek " << k;
    }
    replay.step(3);
    EXPECT_EQ(user(session.scene()), after[5]);
    EXPECT_NE(session.scene().classes.find("lamp"), nullptr);
    replay.step(-4);
    EXPECT_EQ(user(session.scene()), after[1]);
    EXPECT_EQ(session.scene().classes.find("lamp"), nullptr) << "seeking back restores the class table";
    EXPECT_EQ(replay.describe(0), "paint class 1 (red)");
    // Playing applies the lines as their (here: untimed, a quarter second apart) times come.
    replay.seek(0);
    EXPECT_TRUE(replay.advance(0.3));
    EXPECT_EQ(replay.position(), 1u);
    while (!replay.atEnd()) replay.advance(0.25);
    EXPECT_EQ(user(session.scene()), after.back());
}

TEST(SessionLog, AReplayEndsBeforeALineThatCannotBeApplied)
{
    const std::vector<Stroke> strokes = logOf(kPaint + "undo\nundo\n" + kPaint).strokes;
    PaintSession session(slabScene(), SessionParams{});
    SessionReplay replay(session, strokes);
    replay.seek(replay.eventCount());
    EXPECT_NE(replay.error().find("log:4: undo with nothing to undo"), std::string::npos) << replay.error();
    EXPECT_EQ(replay.eventCount(), 2u);
    EXPECT_TRUE(replay.atEnd());
}
