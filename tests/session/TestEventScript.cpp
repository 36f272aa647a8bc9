#include "vdbpaint/core/Error.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/session/EventScript.h"

#include <gtest/gtest.h>

#include <sstream>

using namespace vdbpaint;

namespace {
std::vector<ScriptEvent> parse(const std::string& text)
{
    std::istringstream in(text);
    return parseEventScript(in, "ev.txt", "/base");
}
std::string errorOf(const std::string& text)
{
    try {
        parse(text);
    }
    catch (const InputError& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST(EventScript, ParsesEveryEvent)
{
    const auto events = parse("# a session\nclass 3\npaint 10 20 30 40\nerase 1 2\nlasso 0 0 10 0 10 10\nkey ctrl+z\n"
                              "type chair\nmode train\nradius 0.04\nwait 250\nscreenshot shot.png\ncamera /abs/pose.txt\n");
    ASSERT_EQ(events.size(), 11u);
    EXPECT_EQ(events[0].classId, 3);
    ASSERT_EQ(events[1].pixels.size(), 2u);
    EXPECT_EQ(events[1].pixels[1], Eigen::Vector2d(30, 40));
    EXPECT_EQ(events[1].line, 3);
    EXPECT_EQ(events[4].text, "ctrl+z");
    EXPECT_EQ(events[6].text, "train");
    EXPECT_DOUBLE_EQ(events[7].value, 0.04);
    EXPECT_EQ(events[9].file, std::filesystem::path("/base/shot.png"));
    EXPECT_EQ(events[10].file, std::filesystem::path("/abs/pose.txt"));
}

TEST(EventScript, DisplayEventsNameTheFiveDisplays)
{
    const auto events = parse("display provenance\ndisplay colour\ndisplay labels\ndisplay blend\ndisplay segments\n");
    ASSERT_EQ(events.size(), 5u);
    EXPECT_EQ(events[0].kind, ScriptEvent::Kind::Display);
    EXPECT_EQ(events[0].text, "provenance");
    for (const ScriptEvent& e : events) EXPECT_EQ(displayModeName(parseDisplayMode(e.text)), e.text);
    EXPECT_EQ(parseDisplayMode("provenance"), DisplayMode::Provenance);
    EXPECT_NE(errorOf("class 1\ndisplay sources\n").find("ev.txt:2: unknown display 'sources' (colour, labels, blend, segments or provenance)"),
              std::string::npos)
        << errorOf("class 1\ndisplay sources\n");
    EXPECT_NE(errorOf("display\n").find("ev.txt:1"), std::string::npos);
    EXPECT_NE(errorOf("jump\n").find("display"), std::string::npos) << "the list of events names it";
}

TEST(EventScript, ReplayStepsAndSeeksParse)
{
    const auto events = parse("step\nstep -3\nseek 4\nseek end\n");
    ASSERT_EQ(events.size(), 4u);
    EXPECT_EQ(events[0].kind, ScriptEvent::Kind::Step);
    EXPECT_EQ(events[0].value, 1.0);
    EXPECT_EQ(events[1].value, -3.0);
    EXPECT_EQ(events[2].kind, ScriptEvent::Kind::Seek);
    EXPECT_EQ(events[2].value, 4.0);
    EXPECT_EQ(events[3].value, -1.0) << "the end";
    EXPECT_NE(errorOf("seek\n").find("ev.txt:1: 'seek' takes an event number or 'end'"), std::string::npos);
    EXPECT_NE(errorOf("seek -2\n").find("'seek' needs a whole number >= 0 or 'end'"), std::string::npos);
    EXPECT_NE(errorOf("step 1.5\n").find("'step' needs a whole number"), std::string::npos);
    EXPECT_NE(errorOf("step 1 2\n").find("'step' takes at most one count"), std::string::npos);
}

TEST(EventScript, BadLinesNameTheFileAndLine)
{
    EXPECT_NE(errorOf("class 1\npaint 10\n").find("ev.txt:2"), std::string::npos);
    EXPECT_NE(errorOf("jump 1 2\n").find("unknown event 'jump'"), std::string::npos);
    EXPECT_NE(errorOf("lasso 1 2 3 4\n").find("at least 3"), std::string::npos);
    EXPECT_NE(errorOf("mode paint\n").find("ev.txt:1"), std::string::npos);
    EXPECT_NE(errorOf("wait -5\n").find("'wait' must be 0 to 3600000 ms"), std::string::npos);
    EXPECT_NE(errorOf("wait 99999999999\n").find("ev.txt:1: 'wait' must be 0 to 3600000 ms"), std::string::npos);
    EXPECT_NE(errorOf("class 0\n").find("1..255"), std::string::npos);
    EXPECT_NE(errorOf("paint 1 x\n").find("'x' is not a number"), std::string::npos);
    EXPECT_THROW(readEventScript("/nonexistent/events.txt"), InputError);
}

TEST(EventScript, AByteOrderMarkIsSkippedAndEventsKnowTheirFile)
{
    const std::vector<ScriptEvent> events = parse("\xEF\xBB\xBF" "class 2\nwait 10\n");
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(events[0].classId, 2);
    EXPECT_EQ(events[1].source, "ev.txt");
    EXPECT_EQ(events[1].line, 2);
}
