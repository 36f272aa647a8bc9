#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/StrokeFile.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

ClassTable testClasses()
{
    std::istringstream in("1 wall\n2 floor\n");
    return ClassTable::parse(in, "classes");
}

std::vector<Stroke> parse(const std::string& text, const fs::path& baseDir = ".")
{
    std::istringstream in(text);
    return parseStrokes(in, "strokes.txt", testClasses(), baseDir);
}

void writePose(const fs::path& file, double tx)
{
    std::ofstream(file) << "1 0 0 " << tx << "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
}

} // namespace

TEST(StrokeFile, ParsesEveryKindSkippingCommentsAndBlankLines)
{
    TempDir tmp;
    writePose(tmp.path / "pose.txt", 0.5);
    const std::vector<Stroke> strokes = parse("# a comment\n"
                                              "\n"
                                              "paint 1 0.05 1 2 3   # one dab\n"
                                              "paint 2 0.1 0 0 0 1 0 0 1 1 0\n"
                                              "  erase 0.02 -1 -2 -3\n"
                                              "enclose 2 pose.txt 500,510,320,240 640x480 10 20 30 20 30 40\n",
                                              tmp.path);
    ASSERT_EQ(strokes.size(), 4u);
    EXPECT_EQ(strokes[0].kind, Stroke::Kind::Paint);
    EXPECT_EQ(strokes[0].classId, 1);
    EXPECT_DOUBLE_EQ(strokes[0].radius, 0.05);
    ASSERT_EQ(strokes[0].points.size(), 1u);
    EXPECT_EQ(strokes[0].points[0], Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(strokes[0].line, 3);
    EXPECT_EQ(strokes[1].points.size(), 3u);
    EXPECT_EQ(strokes[1].points[2], Eigen::Vector3d(1, 1, 0));
    EXPECT_EQ(strokes[2].kind, Stroke::Kind::Erase);
    EXPECT_DOUBLE_EQ(strokes[2].radius, 0.02);
    EXPECT_EQ(strokes[2].points[0], Eigen::Vector3d(-1, -2, -3));
    const Stroke& e = strokes[3];
    EXPECT_EQ(e.kind, Stroke::Kind::Enclose);
    EXPECT_EQ(e.classId, 2);
    EXPECT_EQ(e.line, 6);
    EXPECT_DOUBLE_EQ(e.cameraToWorld.translation().x(), 0.5);
    EXPECT_DOUBLE_EQ(e.intrinsics.fx, 500);
    EXPECT_DOUBLE_EQ(e.intrinsics.fy, 510);
    EXPECT_EQ(e.intrinsics.width, 640);
    EXPECT_EQ(e.intrinsics.height, 480);
    ASSERT_EQ(e.polygon.size(), 3u);
    EXPECT_EQ(e.polygon[2], Eigen::Vector2d(30, 40));
}

TEST(StrokeFile, EveryBadLineNamesFileLineAndProblem)
{
    TempDir tmp;
    writePose(tmp.path / "pose.txt", 0.0);
    const std::string poly = " 1 2 3 4 5 6";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"smudge 1 0.05 1 2 3", "unknown stroke 'smudge' (known: paint, erase, enclose, solve)"},
        {"paint 1 0.05", "paint needs"},
        {"paint 1 0.05 1 2", "paint needs"},
        {"paint 1 0.05 1 2 3 4", "paint needs"},
        {"erase 0.05 1 2", "erase needs"},
        {"paint 1 0.05 1 x 3", "'x' is not a finite number"},
        {"paint 1 0.05 1 nan 3", "'nan' is not a finite number"},
        {"erase inf 1 2 3", "'inf' is not a finite number"},
        {"paint 1 0 1 2 3", "radius must be positive"},
        {"erase -0.1 1 2 3", "radius must be positive"},
        {"paint 42 0.05 1 2 3", "class id 42 is not in the class table"},
        {"enclose 42 pose.txt 500,500,320,240 640x480" + poly, "class id 42 is not in the class table"},
        {"paint wall 0.05 1 2 3", "class id 'wall' is not an integer"},
        {"paint 0 0.05 1 2 3", "class 0"},
        {"enclose 1 pose.txt 500,500,320,240 640x480 1 2 3 4", "enclose polygon needs at least 3 points, got 2"},
        {"enclose 1 pose.txt 500,500,320,240 640x480 1 2 3 4 5", "enclose needs"},
        {"enclose 1 pose.txt", "enclose needs"},
        {"enclose 1 pose.txt 500,500,320,240 640by480" + poly, "image size '640by480'"},
        {"enclose 1 pose.txt 500,500,320,240 0x480" + poly, "image size '0x480'"},
        {"enclose 1 pose.txt 500,500,320,240 100000x100000" + poly, "image size '100000x100000' is too large"},
        {"enclose 1 pose.txt 500,500,320 640x480" + poly, "intrinsics"},
        {"enclose 1 missing-pose.txt 500,500,320,240 640x480" + poly, "missing-pose.txt"},
        {"enclose 1 pose.txt 500,500,320,240 640x480 1 2 3 x 5 6", "'x' is not a finite number"},
    };
    for (const auto& [line, problem] : cases) {
        try {
            parse("# header\npaint 1 0.05 0 0 0\n" + line + "\n", tmp.path);
            ADD_FAILURE() << "no error for: " << line;
        } catch (const InputError& e) {
            const std::string what = e.what();
            EXPECT_EQ(what.rfind("strokes.txt:3: ", 0), 0u) << line << " -> " << what;
            EXPECT_NE(what.find(problem), std::string::npos) << line << " -> " << what;
        }
    }
}

TEST(StrokeFile, ReadResolvesPosesBesideTheFileAndNamesMissingFiles)
{
    TempDir tmp;
    fs::create_directories(tmp.path / "session");
    writePose(tmp.path / "session" / "view.txt", 2.0);
    std::ofstream(tmp.path / "session" / "strokes.txt") << "enclose 1 view.txt 500,500,320,240 640x480 0 0 10 0 10 10\n";
    const std::vector<Stroke> strokes = readStrokeFile(tmp.path / "session" / "strokes.txt", testClasses());
    ASSERT_EQ(strokes.size(), 1u);
    EXPECT_DOUBLE_EQ(strokes[0].cameraToWorld.translation().x(), 2.0);

    try {
        readStrokeFile(tmp.path / "nope.txt", testClasses());
        ADD_FAILURE() << "no error for a missing file";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("nope.txt"), std::string::npos) << e.what();
    }
    std::ofstream(tmp.path / "bad.txt") << "paint 1 0.05 0 0 0\n\nerase 0 1 2 3\n";
    try {
        readStrokeFile(tmp.path / "bad.txt", testClasses());
        ADD_FAILURE() << "no error for a bad line";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find((tmp.path / "bad.txt").string() + ":3:"), std::string::npos) << e.what();
    }
}

TEST(StrokeFile, FormatRoundTripsExactly)
{
    Stroke paint;
    paint.kind = Stroke::Kind::Paint;
    paint.classId = 2;
    paint.radius = 1.0 / 3.0;
    paint.points = {{0.1, -1e-7, 123456.789012345}, {1.0 / 7.0, 2e30, -0.0}};
    Stroke erase;
    erase.kind = Stroke::Kind::Erase;
    erase.radius = 0.05;
    erase.points = {{3.141592653589793, 2.718281828459045, -1.4142135623730951}};
    const std::string text = formatStroke(paint) + "\n" + formatStroke(erase) + "\n";
    EXPECT_EQ(text.rfind("paint 2 ", 0), 0u) << text;
    const std::vector<Stroke> back = parse(text);
    ASSERT_EQ(back.size(), 2u);
    EXPECT_EQ(back[0].kind, Stroke::Kind::Paint);
    EXPECT_EQ(back[0].classId, 2);
    EXPECT_EQ(back[0].radius, paint.radius);
    EXPECT_EQ(back[0].points, paint.points);
    EXPECT_EQ(back[1].kind, Stroke::Kind::Erase);
    EXPECT_EQ(back[1].radius, erase.radius);
    EXPECT_EQ(back[1].points, erase.points);

    Stroke enclose;
    enclose.kind = Stroke::Kind::Enclose;
    EXPECT_THROW(formatStroke(enclose), InputError);
}

TEST(StrokeFile, SolveLinesParseAndFormatAndTakeNoArguments)
{
    const std::vector<Stroke> strokes = parse("paint 1 0.05 0 0 0\nsolve\n  solve   # again\npaint 2 0.05 1 0 0\n");
    ASSERT_EQ(strokes.size(), 4u);
    EXPECT_EQ(strokes[1].kind, Stroke::Kind::Solve);
    EXPECT_EQ(strokes[2].kind, Stroke::Kind::Solve);
    EXPECT_EQ(strokes[2].line, 3);
    EXPECT_EQ(formatStroke(strokes[1]), "solve");
    try {
        parse("paint 1 0.05 0 0 0\nsolve 200\n");
        FAIL() << "a solve line with an argument was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("strokes.txt:2"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("solve takes no arguments"), std::string::npos) << e.what();
    }
}
