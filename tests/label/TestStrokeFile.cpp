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
        {"smudge 1 0.05 1 2 3", "unknown stroke 'smudge' (known: paint, erase, enclose, solve;"},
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

    // An enclose line carries its pose inline.
    Stroke enclose;
    enclose.kind = Stroke::Kind::Enclose;
    enclose.classId = 1;
    enclose.cameraToWorld = lookAt({0.1, -0.3, 2.0 / 3.0}, {1, 2, 3}, {0, 0, 1});
    enclose.intrinsics = Intrinsics{500.5, 501.25, 319.5, 239.5, 640, 480};
    enclose.polygon = {{1.5, 2}, {30, 2.25}, {30, 40}};
    const std::vector<Stroke> again = parse(formatStroke(enclose) + "\n");
    ASSERT_EQ(again.size(), 1u);
    EXPECT_EQ(again[0].cameraToWorld.matrix(), enclose.cameraToWorld.matrix());
    EXPECT_EQ(again[0].intrinsics.fy, 501.25);
    EXPECT_EQ(again[0].intrinsics.height, 480);
    EXPECT_EQ(again[0].polygon, enclose.polygon);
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

TEST(StrokeFile, SessionLogLinesParseWithTheirTimesAndFormatBackAsTheyWere)
{
    const std::string pose = "1,0,0,0.5,0,1,0,-0.25,0,0,1,-1";
    const std::vector<std::string> lines = {
        "open /data/scene.vdb",
        "class 3 chair 10 20 30",
        "drag " + pose + " 300,300,159.5,119.5 320x240 0.02 8.5",
        "paint 3 0.05 0 0 0 0.1 0 0",
        "erase 0.04 0.1 0 0",
        "segments 3 4 7",
        "labels 1 2 3 0 -4 5 6 3",
        "undo",
        "redo",
        "mode train",
        "enclose 2 " + pose + " 500,500,320,240 640x480 10 20 30 20 30 40",
        "save /data/my out.vdb",
        "quit",
    };
    std::string text = std::string(kSessionLogHeader) + "\n";
    for (size_t i = 0; i < lines.size(); ++i) text += "@" + std::to_string(i) + ".5 " + lines[i] + "\n";
    const std::vector<Stroke> strokes = parse(text);
    ASSERT_EQ(strokes.size(), lines.size());
    using K = Stroke::Kind;
    const std::vector<K> kinds = {K::Open, K::AddClass, K::Drag, K::Paint, K::Erase, K::Segments, K::Labels,
                                  K::Undo, K::Redo, K::Mode, K::Enclose, K::Save, K::Quit};
    for (size_t i = 0; i < lines.size(); ++i) {
        EXPECT_EQ(strokes[i].kind, kinds[i]) << lines[i];
        EXPECT_EQ(strokes[i].time, double(i) + 0.5) << lines[i];
        EXPECT_EQ(formatStroke(strokes[i]), lines[i]) << "formats back as it was written";
    }
    EXPECT_EQ(strokes[1].text, "chair");
    EXPECT_EQ(strokes[2].intrinsics.width, 320);
    EXPECT_EQ(strokes[2].farDepth, 8.5);
    EXPECT_DOUBLE_EQ(strokes[2].cameraToWorld.translation().y(), -0.25);
    EXPECT_EQ(strokes[5].segments, (std::vector<int32_t>{4, 7}));
    ASSERT_EQ(strokes[6].labels.size(), 2u);
    EXPECT_EQ(strokes[6].labels[1], (Stroke::VoxelLabel{{-4, 5, 6}, 3}));
    EXPECT_EQ(strokes[11].text, "/data/my out.vdb");
}

TEST(StrokeFile, AClassLineLetsLaterLinesPaintItAndAddsItToTheTable)
{
    std::istringstream in("paint 1 0.05 0 0 0\nclass 9 lamp 1 2 3\npaint 9 0.05 0 0 0\n");
    const StrokeLines lines = parseStrokeLines(in, "log", testClasses(), ".");
    EXPECT_TRUE(lines.error.empty()) << lines.error;
    ASSERT_EQ(lines.strokes.size(), 3u);
    ASSERT_NE(lines.classes.find("lamp"), nullptr);
    EXPECT_EQ(lines.classes.find("lamp")->id, 9);
    std::istringstream before("paint 9 0.05 0 0 0\nclass 9 lamp 1 2 3\n");
    EXPECT_NE(parseStrokeLines(before, "log", testClasses(), ".").error.find("log:1: class id 9 is not in the class table"), std::string::npos);
}

TEST(StrokeFile, AFileStopsAtItsFirstBadLineKeepingTheLinesBeforeIt)
{
    std::istringstream in("paint 1 0.05 0 0 0\nundo\nundo 3\npaint 1 0.05 1 1 1\n");
    const StrokeLines lines = parseStrokeLines(in, "log", testClasses(), ".");
    EXPECT_EQ(lines.strokes.size(), 2u);
    EXPECT_EQ(lines.error, "log:3: undo takes no arguments");

    // A session log's last line without its end of line was cut short by a crash; a strokes file's is not.
    const std::string cut = "paint 1 0.05 0 0 0\npaint 1 0.05 1 1 1";
    std::istringstream log(std::string(kSessionLogHeader) + "\n" + cut);
    const StrokeLines logLines = parseStrokeLines(log, "log", testClasses(), ".");
    EXPECT_EQ(logLines.strokes.size(), 1u);
    EXPECT_NE(logLines.error.find("log:3: the line is incomplete"), std::string::npos) << logLines.error;
    EXPECT_EQ(parse(cut).size(), 2u);
}

TEST(StrokeFile, EveryBadSessionLineNamesFileLineAndProblem)
{
    const std::string pose = "1,0,0,0,0,1,0,0,0,0,1,0";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"@x undo", "time 'x' is not a finite number"},
        {"@-1 undo", "time must not be negative"},
        {"@1", "a time needs an event after it"},
        {"drag " + pose + " 300,300,159.5,119.5 320x240 0.02", "drag needs"},
        {"drag 1,0,0 300,300,159.5,119.5 320x240 0.02 8", "an inline pose has 12 comma-separated numbers"},
        {"drag 1,0,0,0,0,1,0,0,0,0,2,0 300,300,159.5,119.5 320x240 0.02 8", "pose is not a rigid transform"},
        {"drag " + pose + " 300,300,159.5,119.5 320x240 8 1", "0 <= near < far"},
        {"segments 1", "segments needs"},
        {"segments 1 0", "segment id 0 is out of range"},
        {"segments 0 4", "class 0"},
        {"labels 1 2 3", "labels needs"},
        {"labels 1 2 3 42", "class id 42 is not in the class table"},
        {"labels 1 2 99999999999 1", "voxel index"},
        {"class 1 floor 1 2 3", "class 1 is 'wall' in the class table, not 'floor'"},
        {"class 3 chair 1 2", "class needs"},
        {"class 3 chair 1 2 256", "colour 256 is out of range"},
        {"class 4 wall 1 2 3", "wall"},
        {"redo now", "redo takes no arguments"},
        {"mode", "mode needs one word"},
        {"save", "save needs a file"},
    };
    for (const auto& [line, problem] : cases) {
        std::istringstream in("paint 1 0.05 0 0 0\n" + line + "\n");
        const StrokeLines lines = parseStrokeLines(in, "log", testClasses(), ".");
        EXPECT_EQ(lines.error.rfind("log:2: ", 0), 0u) << line << " -> " << lines.error;
        EXPECT_NE(lines.error.find(problem), std::string::npos) << line << " -> " << lines.error;
        EXPECT_EQ(lines.strokes.size(), 1u) << line;
    }
}
