// End-to-end tests of `vdbpaint eval` and `vdbpaint simulate-strokes`.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;
namespace fs = std::filesystem;

namespace {


/// A scene (one sdf voxel) whose class 1 "chair" has 4 gt voxels, all labelled right, and class
/// 2 "table" 4, of which 2 are right, 1 labelled chair and 1 unlabelled; each gt voxel is its own
/// instance 1..8. Without @a groundTruth, only the sdf and the classes.
void writeScene(const fs::path& file, bool groundTruth = true)
{
    Scene scene(0.01, 0.04);
    scene.sdf->tree().setValueOn(Coord(0, 0, 0), 0.0f);
    scene.classes.add("chair");
    scene.classes.add("table");
    if (groundTruth) {
        scene.gtLabel = scene.createLabelGrid("gt_label");
        scene.gtInstance = scene.createLabelGrid("gt_instance");
        scene.label = scene.createLabelGrid("label");
        const int predicted[8] = {1, 1, 1, 1, 2, 2, 1, 0};
        for (int i = 0; i < 8; ++i) {
            scene.gtLabel->tree().setValueOn(Coord(i, 0, 0), i < 4 ? 1 : 2);
            scene.gtInstance->tree().setValueOn(Coord(i, 0, 0), i + 1);
            if (predicted[i]) scene.label->tree().setValueOn(Coord(i, 0, 0), predicted[i]);
        }
    }
    scene.save(file);
}

bool hasTemporaries(const fs::path& dir)
{
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
    return false;
}

} // namespace

TEST(LabelCli, EvalPrintsScoresAndAPerClassTable)
{
    TempDir tmp;
    writeScene(tmp.path / "s.vdb");
    const CliResult r = runCli(tmp.path, "eval s.vdb");
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.substr(0, r.out.find('\n')),
              "label vs gt_label: overall 0.750, class-average 0.750, mean IoU 0.650, coverage 0.875 (8 voxels)")
        << r.out;
    EXPECT_NE(r.out.find("chair"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("table"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("0.800"), std::string::npos) << r.out; // chair IoU 4 / 5
    EXPECT_NE(r.out.find("0.500"), std::string::npos) << r.out; // table accuracy and IoU

    const CliResult self = runCli(tmp.path, "eval s.vdb --grid gt_label --gt gt_label");
    ASSERT_EQ(self.rc, 0) << self.err;
    EXPECT_EQ(self.out.rfind("gt_label vs gt_label: overall 1.000, class-average 1.000, mean IoU 1.000, coverage 1.000", 0), 0u)
        << self.out;
}

TEST(LabelCli, EvalMissingOrWrongGridsAreErrorsNamingTheFile)
{
    TempDir tmp;
    writeScene(tmp.path / "s.vdb");
    writeScene(tmp.path / "bare.vdb", false);
    const std::pair<const char*, const char*> cases[] = {{"eval s.vdb --grid nope", "s.vdb"}, {"eval s.vdb --gt nope", "s.vdb"},
                                                         {"eval s.vdb --grid sdf", "s.vdb"}, {"eval bare.vdb", "bare.vdb"},
                                                         {"eval missing.vdb", "missing.vdb"}};
    for (const auto& [args, file] : cases) {
        const CliResult r = runCli(tmp.path, args);
        EXPECT_EQ(r.rc, 1) << args << ": " << r.err;
        EXPECT_NE(r.err.find(file), std::string::npos) << args << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
    }
    EXPECT_NE(runCli(tmp.path, "eval s.vdb --grid sdf").err.find("'sdf'"), std::string::npos);
    EXPECT_NE(runCli(tmp.path, "eval").rc, 0);
    EXPECT_NE(runCli(tmp.path, "eval s.vdb --bogus").rc, 0);
}

TEST(LabelCli, SimulateStrokesWritesAParsableFile)
{
    TempDir tmp;
    writeScene(tmp.path / "s.vdb");
    const CliResult r = runCli(tmp.path, "simulate-strokes s.vdb --per-points 1 --radius 0.03 --seed 9 -o dabs.txt");
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("8 dabs on 8 instances"), std::string::npos) << r.out;
    const std::string text = readText(tmp.path / "dabs.txt");
    EXPECT_EQ(text.rfind("# vdbpaint", 0), 0u) << text;
    EXPECT_NE(text.substr(0, text.find('\n')).find("simulate-strokes"), std::string::npos) << text;
    const std::vector<Stroke> dabs = readStrokeFile(tmp.path / "dabs.txt", Scene::load(tmp.path / "s.vdb").classes);
    ASSERT_EQ(dabs.size(), 8u);
    for (const Stroke& d : dabs) EXPECT_DOUBLE_EQ(d.radius, 0.03);
    EXPECT_FALSE(hasTemporaries(tmp.path));

    ASSERT_EQ(runCli(tmp.path, "simulate-strokes s.vdb --per-points 1 --radius 0.03 --seed 9 -o again.txt").rc, 0);
    EXPECT_EQ(readText(tmp.path / "again.txt").substr(text.find('\n')), text.substr(text.find('\n')));
}

TEST(LabelCli, SimulateStrokesRejectsBadArgumentsAndScenesWithoutGroundTruth)
{
    TempDir tmp;
    writeScene(tmp.path / "s.vdb");
    writeScene(tmp.path / "bare.vdb", false);
    const CliResult bare = runCli(tmp.path, "simulate-strokes bare.vdb -o dabs.txt");
    EXPECT_EQ(bare.rc, 1) << bare.err;
    EXPECT_NE(bare.err.find("bare.vdb"), std::string::npos) << bare.err;
    EXPECT_NE(bare.err.find("gt_instance"), std::string::npos) << bare.err;
    const CliResult missing = runCli(tmp.path, "simulate-strokes missing.vdb -o dabs.txt");
    EXPECT_EQ(missing.rc, 1);
    EXPECT_NE(missing.err.find("missing.vdb"), std::string::npos) << missing.err;
    for (const char* args : {"simulate-strokes s.vdb --per-points 0 -o dabs.txt", "simulate-strokes s.vdb --radius -1 -o dabs.txt",
                             "simulate-strokes s.vdb --per-points many -o dabs.txt", "simulate-strokes s.vdb"})
        EXPECT_NE(runCli(tmp.path, args).rc, 0) << args;
    EXPECT_FALSE(fs::exists(tmp.path / "dabs.txt"));
    EXPECT_FALSE(hasTemporaries(tmp.path));
}
