// `vdbpaint import level_set.vdb`: a level set written by OpenVDB's own tools, with a translated
// transform and a Houdini "Cd" colour grid, is labelled and exported back in place.
#include "../CliRunner.h"
#include "../scene/LevelSetFixtures.h"

#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

const openvdb::Vec3d kOffset(-2.0, 0.37, 1.01);
const openvdb::Vec3f kCentre(0.5f, 0.2f, 0.9f);

/// The sphere of LevelSetFixtures.h around kCentre, moved by kOffset, as "surface".
void writeSphere(const fs::path& file)
{
    writeVdbAtomically(file, movedColouredSphere(kCentre, kOffset, "surface"), openvdb::MetaMap());
}

openvdb::GridBase::Ptr gridNamed(const fs::path& file, const std::string& name)
{
    const openvdb::GridPtrVecPtr grids = readVdb(file);
    for (const openvdb::GridBase::Ptr& g : *grids)
        if (g->getName() == name) return g;
    return nullptr;
}

} // namespace

TEST(VdbImport, ALevelSetFromOpenVdbIsLabelledAndExportedInPlace)
{
    initializeOpenVdb();
    TempDir tmp;
    writeSphere(tmp.path / "sphere.vdb");
    writeText(tmp.path / "classes.txt", "0 background\n1 red\n2 blue\n");
    const openvdb::Vec3d c = openvdb::Vec3d(kCentre) + kOffset;
    writeText(tmp.path / "dabs.strokes", fmt::format("paint 1 0.1 {} {} {}\npaint 2 0.1 {} {} {}\n", c.x() - 0.3, c.y(), c.z(),
                                                     c.x() + 0.3, c.y(), c.z()));
    const CliResult imported = runCli(tmp.path, "import sphere.vdb --classes classes.txt -o s.vdb", "import");
    ASSERT_EQ(imported.rc, 0) << imported.all();
    EXPECT_NE(imported.out.find("imported level set 'surface' at 0.02 m voxels"), std::string::npos) << imported.out;
    EXPECT_NE(imported.err.find("colour from 'Cd'"), std::string::npos) << imported.err;
    ASSERT_EQ(runCli(tmp.path, "label s.vdb --strokes dabs.strokes -o l.vdb", "label").rc, 0);
    const CliResult exported = runCli(tmp.path, "export l.vdb --vdb e.vdb", "export");
    ASSERT_EQ(exported.rc, 0) << exported.all();

    const auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(gridNamed(tmp.path / "e.vdb", "surface"));
    const auto label = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(tmp.path / "e.vdb", "label"));
    ASSERT_TRUE(surface && label);
    EXPECT_TRUE(surface->transform().indexToWorld(openvdb::Vec3d(0)).eq(kOffset, 1e-9)) << "exported where it came from";
    size_t near = 0, total = 0;
    for (auto it = surface->cbeginValueOn(); it; ++it) {
        const double d = (surface->transform().indexToWorld(it.getCoord()) - c).length() - 0.3;
        if (std::abs(d) > 0.02) continue;
        ++total;
        near += std::abs(*it - d) < 0.005;
    }
    EXPECT_GT(total, 5000u);
    EXPECT_GT(double(near) / double(total), 0.99) << "the exported surface is the imported sphere";
    // The painted spots keep their classes where they were painted: the export is in place.
    const auto labelAt = [&](const openvdb::Vec3d& world) {
        return label->tree().getValue(openvdb::Coord::round(label->transform().worldToIndex(world)));
    };
    EXPECT_EQ(labelAt(c - openvdb::Vec3d(0.3, 0, 0)), 1);
    EXPECT_EQ(labelAt(c + openvdb::Vec3d(0.3, 0, 0)), 2);
}

TEST(VdbImport, BadVdbInputIsAnErrorNamingTheFileAndWritesNothing)
{
    initializeOpenVdb();
    TempDir tmp;
    openvdb::FloatGrid::Ptr fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->tree().setValueOn(openvdb::Coord(1, 2, 3), 0.5f);
    writeVdbAtomically(tmp.path / "fog.vdb", {fog}, openvdb::MetaMap());
    CliResult r = runCli(tmp.path, "import fog.vdb -o out.vdb", "fog");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("fog.vdb: no level set"), std::string::npos) << r.err;
    r = runCli(tmp.path, "import fog.vdb --grid density -o out.vdb", "fog-grid");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("is a fog volume"), std::string::npos) << r.err;
    writeSphere(tmp.path / "sphere.vdb");
    r = runCli(tmp.path, "import sphere.vdb --voxel 0.01 -o out.vdb", "voxel");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("--voxel apply to a PLY scan"), std::string::npos) << r.err;
    writeText(tmp.path / "scan.obj", "v 0 0 0\n");
    r = runCli(tmp.path, "import scan.obj -o out.vdb", "obj");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("scan.obj: not a format import reads"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "out.vdb"));
}
