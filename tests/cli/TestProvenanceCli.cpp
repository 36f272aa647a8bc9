// The label_source grid through the commands, on the fused sample room: `label` gives painted
// and propagated voxels, `predict` forest ones and keeps the painted; `info` counts them;
// `export --vdb` writes the grid beside label; `batch` outputs carry it.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The sample room fused at 5 cm with ground truth, simulated dabs propagated (labelled.vdb), a
/// tiny forest trained on it and labelled.vdb predicted with it (predicted.vdb); made once.
const fs::path& room()
{
    static const struct Room {
        fs::path dir = fs::temp_directory_path() / ("vdbpaint-provenance-" + std::to_string(::getpid()));
        Room()
        {
            fs::create_directories(dir);
            for (const char* args : {"sample -o seq --frames 8 --size 160x120", "fuse seq --labels --voxel 0.05 -o scene.vdb",
                                     "simulate-strokes scene.vdb --per-points 100 --seed 2 -o dabs.strokes",
                                     "label scene.vdb --strokes dabs.strokes -o labelled.vdb",
                                     "train labelled.vdb --trees 2 --epochs 4 --per-class 200 --seed 3 -o m.forest",
                                     "predict labelled.vdb --model m.forest --iterations 20 -o predicted.vdb"})
                EXPECT_EQ(runCli(dir, args, "room").rc, 0) << args << ": " << readText(dir / "room.err.txt");
        }
        ~Room() { fs::remove_all(dir); }
    } r;
    return r.dir;
}

/// Every voxel of label has a source and the source follows the label and user labels: none for
/// 0, painted exactly where the label is the user's.
void expectConsistent(const Scene& scene, const std::string& what)
{
    ASSERT_TRUE(scene.label && scene.labelSource) << what;
    EXPECT_EQ(scene.labelSource->activeVoxelCount(), scene.label->activeVoxelCount()) << what;
    const auto user = scene.userLabel->getConstAccessor();
    const auto source = scene.labelSource->getConstAccessor();
    size_t wrong = 0;
    for (auto it = scene.label->cbeginValueOn(); it; ++it) {
        const auto s = static_cast<LabelSource>(source.getValue(it.getCoord()));
        const bool painted = *it != 0 && user.getValue(it.getCoord()) == *it;
        if (*it == 0 ? s != LabelSource::None : painted != (s == LabelSource::Painted) || s == LabelSource::None) ++wrong;
    }
    EXPECT_EQ(wrong, 0u) << what;
}

} // namespace

TEST(ProvenanceCli, LabelGivesPaintedAndPropagatedThenPredictForestAndKeepsThePainted)
{
    const Scene labelled = Scene::load(room() / "labelled.vdb");
    expectConsistent(labelled, "label");
    const LabelSourceCounts a = countLabelSources(*labelled.labelSource);
    EXPECT_GT(a.of(LabelSource::Painted), 0u);
    EXPECT_GT(a.of(LabelSource::Propagated), a.of(LabelSource::Painted)) << "the dabs spread";
    EXPECT_EQ(a.of(LabelSource::Forest), 0u) << "no forest yet";

    const Scene predicted = Scene::load(room() / "predicted.vdb");
    expectConsistent(predicted, "predict");
    const LabelSourceCounts b = countLabelSources(*predicted.labelSource);
    // predict keeps the user labels (the solver clamps them): the same voxels stay painted.
    EXPECT_EQ(b.of(LabelSource::Painted), a.of(LabelSource::Painted));
    EXPECT_GT(b.of(LabelSource::Forest), 0u);
    EXPECT_LT(b.of(LabelSource::None), a.of(LabelSource::None) + 1) << "the forest labels what was unlabelled";
    EXPECT_LE(b.of(LabelSource::Propagated), a.of(LabelSource::Propagated)) << "only labels predict left as they were";
    // Each propagated voxel after predict was propagated before with the same label.
    const auto before = labelled.label->getConstAccessor();
    const auto wasSource = labelled.labelSource->getConstAccessor();
    const auto source = predicted.labelSource->getConstAccessor();
    size_t wrong = 0;
    for (auto it = predicted.label->cbeginValueOn(); it; ++it)
        if (source.getValue(it.getCoord()) == int32_t(LabelSource::Propagated))
            wrong += before.getValue(it.getCoord()) != *it || wasSource.getValue(it.getCoord()) != int32_t(LabelSource::Propagated);
    EXPECT_EQ(wrong, 0u);
}

TEST(ProvenanceCli, InfoCountsTheVoxelsPerSource)
{
    const LabelSourceCounts n = countLabelSources(*Scene::load(room() / "predicted.vdb").labelSource);
    const CliResult r = runCli(room(), "info predicted.vdb", "info");
    ASSERT_EQ(r.rc, 0) << r.all();
    const std::string expected = fmt::format("\n    label_source: painted {}, propagated {}, forest {}, none {}\n", n.of(LabelSource::Painted),
                                             n.of(LabelSource::Propagated), n.of(LabelSource::Forest), n.of(LabelSource::None));
    EXPECT_NE(r.out.find(expected), std::string::npos) << expected << " not in:\n" << r.out;
    EXPECT_NE(r.out.find("  grid 'label_source': int32"), std::string::npos) << r.out;
    EXPECT_EQ(runCli(room(), "info predicted.vdb --check", "check").rc, 0);
}

TEST(ProvenanceCli, ExportWritesLabelSourceBesideLabelOnTheObservedVoxels)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, "export " + quote(room() / "predicted.vdb") + " --vdb dcc.vdb");
    ASSERT_EQ(r.rc, 0) << r.all();
    const openvdb::GridPtrVecPtr grids = readVdb(tmp.path / "dcc.vdb");
    std::vector<std::string> names;
    openvdb::Int32Grid::Ptr exported;
    for (const auto& g : *grids) {
        names.push_back(g->getName());
        if (g->getName() == "label_source") exported = openvdb::gridPtrCast<openvdb::Int32Grid>(g);
    }
    ASSERT_TRUE(exported) << "no Int32 label_source";
    EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 6),
              (std::vector<std::string>{"surface", "density", "color", "label", "label_source", "label_color"}));
    const Scene scene = Scene::load(room() / "predicted.vdb");
    EXPECT_EQ(exported->activeVoxelCount(), scene.sdf->activeVoxelCount());
    const auto source = scene.labelSource->getConstAccessor();
    size_t differ = 0;
    for (auto it = exported->cbeginValueOn(); it; ++it) differ += *it != source.getValue(it.getCoord());
    EXPECT_EQ(differ, 0u) << "the scene's sources, 0 where it has none";
}

TEST(ProvenanceCli, BatchOutputsCarryTheForestsProvenance)
{
    TempDir tmp;
    writeText(tmp.path / "scans.tsv", "id\tinput\nroom\t" + (room() / "scene.vdb").string() + "\n");
    const CliResult r = runCli(tmp.path, "batch scans.tsv --model " + quote(room() / "m.forest") +
                                             " -o out --export labels,vdb --iterations 20 --threads 2");
    ASSERT_EQ(r.rc, 0) << r.all();
    const Scene labels = Scene::load(tmp.path / "out" / "room" / "labels.vdb");
    ASSERT_TRUE(labels.labelSource);
    const LabelSourceCounts n = countLabelSources(*labels.labelSource);
    EXPECT_EQ(n.of(LabelSource::Painted) + n.of(LabelSource::Propagated), 0u) << "nobody painted this scan";
    EXPECT_GT(n.of(LabelSource::Forest), 0u);
    bool exported = false;
    const openvdb::GridPtrVecPtr dcc = readVdb(tmp.path / "out" / "room" / "dcc.vdb");
    for (const auto& g : *dcc) exported = exported || g->getName() == "label_source";
    EXPECT_TRUE(exported);
}

TEST(ProvenanceCli, ImportAndFuseIntoALabelledVolumeKeepItsProvenance)
{
    TempDir tmp;
    const LabelSourceCounts before = countLabelSources(*Scene::load(room() / "labelled.vdb").labelSource);
    ASSERT_EQ(runCli(tmp.path, "export " + quote(room() / "scene.vdb") + " --mesh scan.ply").rc, 0);
    for (const std::string& args : {"import scan.ply --into " + quote(room() / "labelled.vdb") + " -o merged.vdb",
                                    "fuse " + quote(room() / "seq") + " --frames 0:2:1 --into " + quote(room() / "labelled.vdb") +
                                        " -o fused.vdb"}) {
        const CliResult r = runCli(tmp.path, args);
        ASSERT_EQ(r.rc, 0) << args << ": " << r.all();
    }
    for (const char* file : {"merged.vdb", "fused.vdb"}) {
        const Scene scene = Scene::load(tmp.path / file);
        ASSERT_TRUE(scene.labelSource) << file;
        EXPECT_EQ(countLabelSources(*scene.labelSource).voxels, before.voxels) << file;
    }
}
