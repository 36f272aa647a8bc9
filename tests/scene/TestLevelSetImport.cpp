// Level sets written by other tools (here OpenVDB's own createLevelSetSphere, as Houdini's VDB
// from Polygons would) become scenes at their own voxels and transform, with their colour.
#include "../TestData.h"
#include "LevelSetFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/LevelSetImport.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

const openvdb::Vec3d kOffset(0.013, 0.5, -0.25); ///< the transform's translation, metres
const openvdb::Vec3f kCentre(1.2f, -0.4f, 0.7f);

/// The sphere of LevelSetFixtures.h around kCentre, moved by kOffset, as "collision".
openvdb::GridPtrVec sphereGrids() { return movedColouredSphere(kCentre, kOffset, "collision"); }

void write(const fs::path& file, const openvdb::GridPtrVec& grids) { writeVdbAtomically(file, grids, openvdb::MetaMap()); }

std::string importError(const fs::path& file, const LevelSetImportParams& params = {})
{
    try {
        importLevelSet(file, params);
    } catch (const InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no InputError for " << file;
    return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

} // namespace

TEST(LevelSetImport, ASphereFromOpenVdbKeepsItsVoxelsTransformAndColour)
{
    initializeOpenVdb();
    TempDir tmp;
    const openvdb::GridPtrVec grids = sphereGrids();
    write(tmp.path / "sphere.vdb", grids);
    LevelSetSource used;
    const Scene scene = importLevelSet(tmp.path / "sphere.vdb", {}, &used);
    EXPECT_EQ(used.grid, "collision");
    EXPECT_EQ(used.colorGrid, "Cd");
    EXPECT_NEAR(scene.voxelSize(), 0.02, 1e-8) << "createLevelSetSphere takes a float voxel size";
    EXPECT_NEAR(scene.truncation(), 0.06, 1e-7) << "the band's half-width";
    EXPECT_TRUE(scene.indexOrigin().eq(kOffset, 1e-12));
    const auto& sphere = static_cast<const openvdb::FloatGrid&>(*grids[0]);
    EXPECT_EQ(scene.sdf->activeVoxelCount(), sphere.activeVoxelCount());
    EXPECT_EQ(scene.weight->activeVoxelCount(), sphere.activeVoxelCount());
    const openvdb::Vec3d centre = openvdb::Vec3d(kCentre) + kOffset;
    size_t checked = 0;
    auto color = scene.color->getConstAccessor();
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it, ++checked) {
        const openvdb::Vec3d w = scene.transform()->indexToWorld(it.getCoord());
        ASSERT_NEAR(*it, (w - centre).length() - 0.3, 0.002) << "distances from the sphere in world space";
        ASSERT_EQ(color.getValue(it.getCoord()), w.x() < centre.x() ? kSphereRed : kSphereBlue);
    }
    EXPECT_GT(checked, 10000u);
}

TEST(LevelSetImport, TheGridIsFoundByClassByNameOrAsGiven)
{
    initializeOpenVdb();
    TempDir tmp;
    openvdb::GridPtrVec grids = sphereGrids();
    grids[0]->setGridClass(openvdb::GRID_UNKNOWN);
    grids[0]->setName("surface");
    write(tmp.path / "unclassed.vdb", grids);
    LevelSetSource used;
    importLevelSet(tmp.path / "unclassed.vdb", {}, &used);
    EXPECT_EQ(used.grid, "surface");
    grids[0]->setName("walls");
    write(tmp.path / "named.vdb", grids);
    EXPECT_TRUE(contains(importError(tmp.path / "named.vdb"), "no level set"));
    importLevelSet(tmp.path / "named.vdb", {"walls"}, &used);
    EXPECT_EQ(used.grid, "walls");
    EXPECT_TRUE(contains(importError(tmp.path / "named.vdb", {"floor"}), "no grid named 'floor' (grids: 'walls' (float"));
}

TEST(LevelSetImport, FogVolumesWrongTypesAndTransformsAreErrorsNamingFileAndGrid)
{
    initializeOpenVdb();
    TempDir tmp;
    openvdb::FloatGrid::Ptr fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->tree().setValueOn(openvdb::Coord(1, 2, 3), 0.5f);
    write(tmp.path / "fog.vdb", {fog});
    std::string e = importError(tmp.path / "fog.vdb");
    EXPECT_TRUE(contains(e, "fog.vdb: no level set")) << e;
    EXPECT_TRUE(contains(e, "'density' (float, fog volume)")) << e;
    e = importError(tmp.path / "fog.vdb", {"density"});
    EXPECT_TRUE(contains(e, "grid 'density' (float, fog volume) is a fog volume")) << e;

    openvdb::GridPtrVec grids = sphereGrids();
    openvdb::math::Transform::Ptr rotated = grids[0]->transform().copy();
    rotated->preRotate(0.4, openvdb::math::Y_AXIS);
    grids[0]->setTransform(rotated);
    write(tmp.path / "rotated.vdb", grids);
    e = importError(tmp.path / "rotated.vdb");
    EXPECT_TRUE(contains(e, "rotated.vdb: grid 'collision' (float, level set) has a rotated")) << e;

    grids = sphereGrids();
    openvdb::FloatGrid::Ptr grey = openvdb::FloatGrid::create(0.0f);
    grey->setName("Cd");
    write(tmp.path / "grey.vdb", {grids[0], grey});
    e = importError(tmp.path / "grey.vdb");
    EXPECT_TRUE(contains(e, "grey.vdb: colour grid 'Cd' (float, unknown) is not a vec3s grid")) << e;

    openvdb::Int32Grid::Ptr ints = openvdb::Int32Grid::create(0);
    ints->setName("sdf");
    write(tmp.path / "ints.vdb", {ints});
    EXPECT_TRUE(contains(importError(tmp.path / "ints.vdb", {"sdf"}), "is not a float grid")) << e;

    openvdb::FloatGrid::Ptr broken = openvdb::gridPtrCast<openvdb::FloatGrid>(sphereGrids()[0]);
    broken->tree().setValueOn(openvdb::Coord(0, 0, 0), 5.0f); // outside the +-background band
    write(tmp.path / "broken.vdb", {broken});
    e = importError(tmp.path / "broken.vdb");
    EXPECT_TRUE(contains(e, "broken.vdb: grid 'collision' (float, level set) is not a narrow-band level set")) << e;
}
