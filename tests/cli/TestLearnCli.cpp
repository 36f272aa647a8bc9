// End-to-end tests of `vdbpaint train` and `vdbpaint predict` on the labelled two-colour plane.
#include "../CliRunner.h"
#include "../TestData.h"
#include "../label/LabelFixtures.h"

#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The two-colour plane, labelled by half (1 red: x < 0, 2 blue: x >= 0) when @a labelled.
void writePlane(const fs::path& file, bool labelled)
{
    Scene scene = twoColourPlane();
    if (labelled) {
        scene.label = scene.createLabelGrid("label");
        for (auto it = scene.sdf->cbeginValueOn(); it; ++it) scene.label->tree().setValue(it.getCoord(), it.getCoord().x() < 0 ? 1 : 2);
    }
    scene.save(file);
}

} // namespace

TEST(LearnCli, TrainThenPredictLabelsAnUnlabelledVolume)
{
    TempDir tmp;
    writePlane(tmp.path / "painted.vdb", true);
    writePlane(tmp.path / "new.vdb", false);
    const CliResult train = runCli(tmp.path, "train painted.vdb -o m.forest --trees 4 --epochs 8 --per-class 200 --up 0,0,1 --seed 3");
    ASSERT_EQ(train.rc, 0) << train.err;
    EXPECT_NE(train.out.find("samples of 2 classes"), std::string::npos) << train.out;
    EXPECT_NE(train.out.find("ms per 5000 samples per tree"), std::string::npos) << train.out;
    const CliResult predict = runCli(tmp.path, "predict new.vdb --model m.forest -o out.vdb --up 0,0,1 --iterations 20");
    ASSERT_EQ(predict.rc, 0) << predict.err;
    EXPECT_NE(predict.out.find("M voxels per second"), std::string::npos) << predict.out;
    const Scene out = Scene::load(tmp.path / "out.vdb");
    ASSERT_TRUE(out.forestLabel && out.label && out.labelQ);
    size_t right = 0, total = 0;
    for (auto it = out.label->cbeginValueOn(); it; ++it, ++total) right += *it == (it.getCoord().x() < 0 ? 1 : 2);
    EXPECT_GT(double(right) / total, 0.95) << right << " of " << total;
    // Same seed, same model bytes.
    ASSERT_EQ(runCli(tmp.path, "train painted.vdb -o again.forest --trees 4 --epochs 8 --per-class 200 --up 0,0,1 --seed 3").rc, 0);
    EXPECT_EQ(readText(tmp.path / "m.forest"), readText(tmp.path / "again.forest"));
}

// The model carries the class table it was trained with: a scan imported without --classes is
// labelled with it, and a scene whose table disagrees gets a warning naming the classes.
TEST(LearnCli, PredictUsesTheModelsClassesWhenTheSceneHasNone)
{
    TempDir tmp;
    writePlane(tmp.path / "painted.vdb", true);
    ASSERT_EQ(runCli(tmp.path, "train painted.vdb -o m.forest --trees 4 --epochs 8 --per-class 200 --up 0,0,1 --seed 3").rc, 0);
    ASSERT_EQ(runCli(tmp.path, "export painted.vdb --mesh plane.ply").rc, 0);
    ASSERT_EQ(runCli(tmp.path, "import plane.ply --voxel 0.01 -o scan.vdb").rc, 0);
    ASSERT_LT(Scene::load(tmp.path / "scan.vdb").classes.size(), 2u) << "imported without --classes";
    const CliResult predict = runCli(tmp.path, "predict scan.vdb --model m.forest -o out.vdb --up 0,0,1 --iterations 20");
    ASSERT_EQ(predict.rc, 0) << predict.err;
    EXPECT_NE(predict.err.find("using the 4 classes m.forest was trained with"), std::string::npos) << predict.err;
    const Scene out = Scene::load(tmp.path / "out.vdb");
    ASSERT_TRUE(out.classes.find("red") && out.classes.find("blue"));
    ASSERT_TRUE(out.label && out.forestLabel);

    // On the plane it was trained on, without its classes, the labels are the model's.
    Scene bare = twoColourPlane();
    bare.classes = ClassTable();
    bare.save(tmp.path / "bare.vdb");
    ASSERT_EQ(runCli(tmp.path, "predict bare.vdb --model m.forest -o bare-out.vdb --up 0,0,1 --iterations 20").rc, 0);
    const Scene labelled = Scene::load(tmp.path / "bare-out.vdb");
    size_t right = 0, total = 0;
    for (auto it = labelled.label->cbeginValueOn(); it; ++it, ++total) right += *it == (it.getCoord().x() < 0 ? 1 : 2);
    EXPECT_GT(double(right) / double(std::max<size_t>(total, 1)), 0.95) << right << " of " << total;
    EXPECT_EQ(labelled.classes.find(1)->name, "red");

    Scene renamed = twoColourPlane();
    std::istringstream classes("0 background\n1 wall\n2 blue\n");
    renamed.classes = ClassTable::parse(classes, "renamed");
    renamed.save(tmp.path / "renamed.vdb");
    const CliResult warned = runCli(tmp.path, "predict renamed.vdb --model m.forest -o out2.vdb --up 0,0,1 --iterations 5");
    ASSERT_EQ(warned.rc, 0) << warned.err;
    EXPECT_NE(warned.err.find("id 1 is 'wall' here, 'red' in m.forest"), std::string::npos) << warned.err;
    EXPECT_TRUE(Scene::load(tmp.path / "out2.vdb").classes.find("spare")) << "the model's classes the scene lacked are added";
}

TEST(LearnCli, BadInputsAreErrorsNamingTheFile)
{
    TempDir tmp;
    writePlane(tmp.path / "bare.vdb", false);
    CliResult r = runCli(tmp.path, "train bare.vdb -o m.forest");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("bare.vdb"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "m.forest"));

    writeText(tmp.path / "junk.forest", "not a forest at all");
    r = runCli(tmp.path, "predict bare.vdb --model junk.forest -o out.vdb");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("junk.forest"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "out.vdb"));
    EXPECT_NE(runCli(tmp.path, "predict bare.vdb --model missing.forest -o out.vdb").rc, 0);
    EXPECT_NE(runCli(tmp.path, "train bare.vdb -o m.forest --up 0,0,0").rc, 0);
    r = runCli(tmp.path, "train bare.vdb -o m.forest --splits 0");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("--splits"), std::string::npos) << r.err;
}
