#include "../TestData.h"

#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <map>
#include <string>
#include <utility>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;

namespace {

/// (class id, probability * 255) pairs, best first.
int64_t packed(std::initializer_list<std::pair<int, int>> slots)
{
    ClassDistribution d;
    int s = 0;
    for (const auto& [id, quanta] : slots) {
        d.classes[s] = static_cast<uint8_t>(id);
        d.quanta[s++] = static_cast<uint8_t>(quanta);
    }
    return d.pack();
}

std::map<std::string, openvdb::GridBase::Ptr> byName(const openvdb::GridPtrVecPtr& grids)
{
    std::map<std::string, openvdb::GridBase::Ptr> out;
    for (const auto& g : *grids) out[g->getName()] = g;
    return out;
}

/// A few observed voxels; classes chair (1), table (2), lamp (3) in the table.
Scene smallScene()
{
    Scene scene(0.01, 0.04);
    for (const Coord& c : {Coord(0, 0, 0), Coord(1, 0, 0), Coord(20, 0, 0), Coord(-5, 3, 2)})
        scene.sdf->tree().setValueOn(c, 0.0f);
    scene.classes.add("chair");
    scene.classes.add("table");
    scene.classes.add("lamp");
    return scene;
}

} // namespace

// Q lists chair, table, class 7 (not in the table) and background, never lamp; its voxels lie in
// three leaves. Expected: prob_chair, prob_table, prob_7 and nothing else, holding the packed
// probabilities (half float on disk), fog volumes on the scene's transform.
TEST(ProbabilityExport, OneHalfFloatFogGridPerClassInQ)
{
    TempDir tmp;
    Scene scene = smallScene();
    scene.labelQ = openvdb::Int64Grid::create(0);
    scene.labelQ->setName("label_q");
    scene.labelQ->setTransform(scene.transform());
    scene.labelQ->tree().setValueOn(Coord(0, 0, 0), packed({{1, 200}, {2, 40}, {0, 15}}));
    scene.labelQ->tree().setValueOn(Coord(1, 0, 0), packed({{2, 255}}));
    scene.labelQ->tree().setValueOn(Coord(20, 0, 0), packed({{7, 128}, {1, 100}}));
    scene.labelQ->tree().setValueOn(Coord(-5, 3, 2), packed({{0, 255}}));
    const std::map<std::string, std::map<Coord, int>> expected = {
        {"prob_chair", {{Coord(0, 0, 0), 200}, {Coord(20, 0, 0), 100}}},
        {"prob_table", {{Coord(0, 0, 0), 40}, {Coord(1, 0, 0), 255}}},
        {"prob_7", {{Coord(20, 0, 0), 128}}},
    };

    const auto file = tmp.path / "dcc.vdb";
    const std::vector<std::string> written = exportDccVdb(scene, file);
    EXPECT_EQ(written, (std::vector<std::string>{"surface", "density", "color", "label", "label_source", "label_color", "prob_chair",
                                                 "prob_table", "prob_7"}));
    auto grids = byName(readVdb(file));
    size_t probGrids = 0;
    for (const auto& [name, g] : grids) probGrids += name.rfind("prob_", 0) == 0;
    EXPECT_EQ(probGrids, expected.size());
    for (const auto& [name, voxels] : expected) {
        SCOPED_TRACE(name);
        ASSERT_TRUE(grids.count(name));
        const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(grids[name]);
        ASSERT_TRUE(grid) << grids[name]->type();
        EXPECT_EQ(grid->getGridClass(), openvdb::GRID_FOG_VOLUME);
        EXPECT_TRUE(grid->saveFloatAsHalf());
        EXPECT_EQ(grid->background(), 0.0f);
        EXPECT_TRUE(grid->transform() == *scene.transform());
        EXPECT_EQ(grid->activeVoxelCount(), voxels.size());
        const auto acc = grid->getConstAccessor();
        for (const auto& [ijk, quanta] : voxels) {
            const float p = quanta * (1.0f / 255.0f);
            EXPECT_TRUE(acc.isValueOn(ijk)) << ijk;
            EXPECT_NEAR(acc.getValue(ijk), p, 1.0f / 255.0f) << ijk;
            // Stored as half: the value read back is the half nearest the probability.
            EXPECT_EQ(acc.getValue(ijk), float(openvdb::math::half(p))) << ijk;
        }
        // Voxels of Q that do not list the class hold 0, inactive.
        for (const Coord& ijk : {Coord(0, 0, 0), Coord(1, 0, 0), Coord(20, 0, 0), Coord(-5, 3, 2)})
            if (!voxels.count(ijk)) {
                EXPECT_FALSE(acc.isValueOn(ijk)) << ijk;
                EXPECT_EQ(acc.getValue(ijk), 0.0f) << ijk;
            }
    }
    EXPECT_FALSE(grids.count("prob_lamp"));
    EXPECT_FALSE(grids.count("prob_background"));
}

TEST(ProbabilityExport, NoMarginalsNoProbabilityGrids)
{
    TempDir tmp;
    const Scene scene = smallScene();
    const auto file = tmp.path / "dcc.vdb";
    EXPECT_EQ(exportDccVdb(scene, file), (std::vector<std::string>{"surface", "density", "color", "label", "label_source", "label_color"}));
    const openvdb::GridPtrVecPtr grids = readVdb(file);
    EXPECT_EQ(grids->size(), 6u);
    for (const auto& g : *grids) EXPECT_NE(g->getName().rfind("prob_", 0), 0u) << g->getName();
}
