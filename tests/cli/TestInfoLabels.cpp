// End-to-end tests of `vdbpaint info` on volumes with label grids.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;
namespace fs = std::filesystem;

namespace {


/// The lines `info` prints for grid @a name: from its "grid '<name>'" line to the next grid or
/// the class list; empty when the grid is not listed.
std::string gridSection(const std::string& out, const std::string& name)
{
    const size_t begin = out.find("  grid '" + name + "'");
    if (begin == std::string::npos) return {};
    const size_t next = std::min(out.find("\n  grid '", begin + 1), out.find("\n  classes", begin + 1));
    return out.substr(begin, next == std::string::npos ? std::string::npos : next - begin);
}

/// The voxel count `info` prints for class @a id in @a section, -1 when absent.
long long classVoxels(const std::string& section, int id, const std::string& name)
{
    std::smatch m;
    if (!std::regex_search(section, m, std::regex("\n +" + std::to_string(id) + " " + name + " +(\\d+)\n?"))) return -1;
    return std::stoll(m[1]);
}

} // namespace

// "label": chair (1) on 3 voxels in two leaves, table (2) on 2 voxels plus an active tile of one
// leaf's size (512 voxels), 1 voxel 0; "user_label": chair 1 voxel, class 5 (not in the table)
// 2 voxels; "label_q" on 4 voxels.
TEST(CliInfoLabels, CountsVoxelsPerClassAndQBytes)
{
    TempDir tmp;
    {
        Scene scene(0.01, 0.04);
        scene.sdf->tree().setValueOn(Coord(0, 0, 0), 0.0f);
        scene.classes.add("chair");
        scene.classes.add("table");
        scene.label = scene.createLabelGrid("label");
        for (const Coord& c : {Coord(0, 0, 0), Coord(1, 0, 0), Coord(30, 0, 0)}) scene.label->tree().setValueOn(c, 1);
        for (const Coord& c : {Coord(2, 0, 0), Coord(-9, 4, 4)}) scene.label->tree().setValueOn(c, 2);
        scene.label->tree().setValueOn(Coord(3, 0, 0), 0);
        scene.label->tree().addTile(1, Coord(64, 0, 0), 2, true);
        scene.userLabel = scene.createLabelGrid("user_label");
        scene.userLabel->tree().setValueOn(Coord(0, 0, 0), 1);
        for (const Coord& c : {Coord(5, 0, 0), Coord(40, 0, 0)}) scene.userLabel->tree().setValueOn(c, 5);
        scene.labelQ = openvdb::Int64Grid::create(0);
        scene.labelQ->setName("label_q");
        scene.labelQ->setTransform(scene.transform());
        for (const Coord& c : {Coord(0, 0, 0), Coord(1, 0, 0), Coord(2, 0, 0), Coord(3, 0, 0)})
            scene.labelQ->tree().setValueOn(c, ClassDistribution::certain(1));
        scene.save(tmp.path / "scene.vdb");
    }
    const CliResult r = runCli(tmp.path, "info scene.vdb");
    ASSERT_EQ(r.rc, 0) << r.out << r.err;

    const std::string label = gridSection(r.out, "label");
    ASSERT_NE(label.find("voxels per class"), std::string::npos) << r.out;
    EXPECT_EQ(classVoxels(label, 0, "background"), 1) << label;
    EXPECT_EQ(classVoxels(label, 1, "chair"), 3) << label;
    EXPECT_EQ(classVoxels(label, 2, "table"), 2 + 512) << label;

    const std::string user = gridSection(r.out, "user_label");
    ASSERT_NE(user.find("voxels per class"), std::string::npos) << r.out;
    EXPECT_EQ(classVoxels(user, 1, "chair"), 1) << user;
    EXPECT_EQ(classVoxels(user, 5, "\\?"), 2) << user;
    EXPECT_EQ(classVoxels(user, 2, "table"), -1) << "classes without voxels are not listed:\n" << user;

    const std::string q = gridSection(r.out, "label_q");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(q, m, std::regex(R"(([0-9.]+) bytes per active voxel)"))) << r.out;
    openvdb::GridBase::Ptr qGrid;
    const openvdb::GridPtrVecPtr grids = readVdb(tmp.path / "scene.vdb");
    for (const auto& g : *grids)
        if (g->getName() == "label_q") qGrid = g;
    ASSERT_TRUE(qGrid);
    EXPECT_NEAR(std::stod(m[1]), double(qGrid->memUsage()) / 4.0, 0.01) << q;

    // Grids other than label and user_label get no class table.
    EXPECT_EQ(gridSection(r.out, "sdf").find("voxels per class"), std::string::npos) << r.out;
    EXPECT_EQ(q.find("voxels per class"), std::string::npos) << r.out;
}

TEST(CliInfoLabels, UnlabelledSceneHasNoClassCounts)
{
    TempDir tmp;
    {
        Scene scene(0.01, 0.04);
        scene.sdf->tree().setValueOn(Coord(0, 0, 0), 0.0f);
        scene.save(tmp.path / "scene.vdb");
    }
    const CliResult r = runCli(tmp.path, "info scene.vdb");
    ASSERT_EQ(r.rc, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("grid 'sdf'"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("voxels per class"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("bytes per active voxel"), std::string::npos) << r.out;
}
