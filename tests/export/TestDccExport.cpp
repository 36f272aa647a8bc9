#include "../CliRunner.h"
#include "../label/LabelFixtures.h"
#include "../TestData.h"

#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <sstream>
#include <string>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

std::map<std::string, openvdb::GridBase::Ptr> gridsByName(const openvdb::GridPtrVecPtr& grids)
{
    std::map<std::string, openvdb::GridBase::Ptr> out;
    for (const auto& g : *grids) out[g->getName()] = g;
    return out;
}

/// The two-colour plane labelled chair (x < -5), table (-5 <= x < 5) and class 7, missing from
/// the table (x >= 10); 5 <= x < 10 unlabelled.
Scene labelledPlane()
{
    Scene scene = twoColourPlane();
    scene.classes.insert({1, "chair", {200, 10, 20}}, "test");
    scene.classes.insert({2, "table", {10, 220, 30}}, "test");
    scene.label = scene.createLabelGrid("label");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) {
        const int x = it.getCoord().x();
        scene.label->tree().setValueOn(it.getCoord(), x < -5 ? 1 : x < 5 ? 2 : x < 10 ? 0 : 7);
    }
    return scene;
}

} // namespace

TEST(DccExport, LabelColorHoldsEachLabelledVoxelsClassColour)
{
    TempDir tmp;
    const Scene scene = labelledPlane();
    exportDccVdb(scene, tmp.path / "dcc.vdb");
    auto grids = gridsByName(readVdb(tmp.path / "dcc.vdb"));
    ASSERT_TRUE(grids.count("label_color") && grids.count("label"));
    ASSERT_EQ(grids["label_color"]->type(), openvdb::Vec3SGrid::gridType());
    const auto color = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids["label_color"]);
    const auto label = openvdb::gridPtrCast<openvdb::Int32Grid>(grids["label"]);
    EXPECT_EQ(color->transform(), label->transform());
    EXPECT_EQ(color->background(), openvdb::Vec3s(0.0f));

    const auto expected = [&](int id) {
        const auto rgb = scene.classes.colorOf(id);
        return openvdb::Vec3s(rgb[0], rgb[1], rgb[2]) / 255.0f;
    };
    EXPECT_NEAR(expected(1)[0], 200.0f / 255.0f, 1e-6f);  // the table's colours, not the palette's
    auto colorAcc = color->getConstAccessor();
    std::map<int, size_t> seen;
    for (auto it = label->cbeginValueOn(); it; ++it) {
        openvdb::Vec3s c;
        const bool on = colorAcc.probeValue(it.getCoord(), c);
        ASSERT_EQ(on, *it != 0) << it.getCoord();
        if (!on) continue;
        ASSERT_TRUE(c.eq(expected(*it), 1e-6f)) << it.getCoord() << " class " << *it << ": " << c;
        ++seen[*it];
    }
    EXPECT_EQ(seen.size(), 3u);  // chair, table and class 7 (a palette colour)
    size_t labelled = 0;
    for (const auto& entry : seen) labelled += entry.second;
    EXPECT_EQ(color->activeVoxelCount(), labelled);
}

TEST(DccExport, AnUnlabelledSceneHasAnEmptyLabelColorGrid)
{
    const Scene scene = twoColourPlane();
    auto grids = gridsByName(std::make_shared<openvdb::GridPtrVec>(dccGrids(scene)));
    ASSERT_TRUE(grids.count("label_color"));
    EXPECT_EQ(grids["label_color"]->activeVoxelCount(), 0u);
}

// A reader other than ours: Debian's vdb_print (libopenvdb-tools) lists the exported grids with
// their value types and classes.
TEST(DccExport, VdbPrintListsTheGridsWithTheirTypes)
{
    VDBPAINT_REQUIRE_TOOL("vdb_print", "libopenvdb-tools");
    TempDir tmp;
    Scene scene = labelledPlane();
    scene.labelQ = openvdb::Int64Grid::create(0);
    ClassDistribution q;
    q.classes = {1, 2, 0, 0};
    q.quanta = {200, 55, 0, 0};
    scene.labelQ->tree().setValueOn(openvdb::Coord(0, 0, 0), q.pack());
    exportDccVdb(scene, tmp.path / "dcc.vdb");
    ASSERT_EQ(run("vdb_print -l " + quote(tmp.path / "dcc.vdb") + " >" + quote(tmp.path / "print.txt") + " 2>&1"), 0);

    // "Name: <grid>" opens a grid's block; its tree type ("Type: Tree_<value type>_5_4_3") and
    // class ("class: level set") follow.
    std::map<std::string, std::string> types, classes;
    std::istringstream in(readText(tmp.path / "print.txt"));
    std::string line, name;
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_match(line, m, std::regex(R"(Name: (\S+))"))) name = m[1];
        else if (std::regex_match(line, m, std::regex(R"(\s*Type: Tree_([a-z0-9]+)_5_4_3)"))) types[name] = m[1];
        else if (std::regex_match(line, m, std::regex(R"(\s*class: (.+))"))) classes[name] = m[1];
    }
    const std::map<std::string, std::string> expected = {
        {"surface", "float"}, {"density", "float"}, {"color", "vec3s"}, {"label", "int32"}, {"label_source", "int32"},
        {"label_color", "vec3s"}, {"prob_chair", "float"}, {"prob_table", "float"}};
    EXPECT_EQ(types, expected) << readText(tmp.path / "print.txt");
    EXPECT_EQ(classes["surface"], "level set");
    EXPECT_EQ(classes["density"], "fog volume");
    EXPECT_EQ(classes["prob_chair"], "fog volume");
}
