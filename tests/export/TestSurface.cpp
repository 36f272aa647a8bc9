#include "../fusion/AnalyticFrames.h"
#include "../label/LabelFixtures.h"
#include "../TestData.h"

#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/export/Surface.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"

#include <gtest/gtest.h>
#include <openvdb/math/Operators.h>
#include <openvdb/util/Util.h>

#include <fstream>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A plane tilted 60 degrees from the optical axis, seen from one camera: projective distances
/// along the axis are 1/cos(60) = 2x the true distance.
Scene fusedObliquePlane()
{
    Scene scene(0.01, 0.05);
    TsdfIntegrator integrator(scene, FusionParams{});
    const Eigen::Vector3d n = Eigen::Vector3d(std::sin(M_PI / 3), 0, -std::cos(M_PI / 3));
    for (int i = 0; i < 3; ++i)
        integrator.integrate(renderFrame(testCamera(), lookAt({0, 0.02 * i, 0}, {0, 0.02 * i, 1}, {0, -1, 0}), planeHit(n, -1.0 * std::cos(M_PI / 3))));
    integrator.flush();
    return scene;
}

double medianGradientNear(const openvdb::FloatGrid& grid, float band)
{
    std::vector<double> g;
    auto acc = grid.getConstAccessor();
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (std::abs(*it) > band) continue;
        bool inside = true;  // all 6 neighbours active: a clean central difference
        for (int k = 0; k < 6 && inside; ++k) inside = acc.isValueOn(it.getCoord() + openvdb::util::COORD_OFFSETS[k]);
        if (!inside) continue;
        g.push_back(openvdb::math::ISGradient<openvdb::math::CD_2ND>::result(acc, it.getCoord()).length() / grid.voxelSize()[0]);
    }
    if (g.empty()) return 0;
    std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
    return g[g.size() / 2];
}

} // namespace

TEST(Surface, RedistancingMakesTheGradientUnit)
{
    const Scene scene = fusedObliquePlane();
    const double raw = medianGradientNear(*scene.sdf, 0.02f);
    EXPECT_GT(raw, 1.6);  // projective: about 1/cos(60 deg) = 2
    const openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);
    EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_FLOAT_EQ(surface->background(), static_cast<float>(scene.truncation()));
    EXPECT_NEAR(medianGradientNear(*surface, 0.02f), 1.0, 0.1);
}

TEST(Surface, MeshIsWoundTowardsTheCamera)
{
    Scene scene(0.01, 0.04);
    TsdfIntegrator integrator(scene, FusionParams{});
    integrator.integrate(renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0)));
    const TriangleMesh mesh = extractTriangleMesh(scene);
    ASSERT_FALSE(mesh.triangles.empty());
    size_t towards = 0;
    for (const auto& t : mesh.triangles) {
        const openvdb::Vec3s n = (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]);
        if (n.z() < 0) ++towards;  // the camera at the origin looks along +z: outside is -z
    }
    EXPECT_EQ(towards, mesh.triangles.size());
    // No false surface at the back of the band: every vertex lies on the plane.
    for (const auto& p : mesh.points) ASSERT_NEAR(p.z(), 1.0, 0.005);
}

TEST(Surface, PlyHasColourAndTheDeclaredCounts)
{
    TempDir tmp;
    Scene scene(0.01, 0.04);
    TsdfIntegrator integrator(scene, FusionParams{});
    integrator.integrate(renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0), {10, 20, 30}));
    integrator.flush();
    const TriangleMesh mesh = extractTriangleMesh(scene);
    const auto file = tmp.path / "m.ply";
    writePly(file, mesh);
    std::ifstream in(file, std::ios::binary);
    std::string line, header;
    while (std::getline(in, line) && line != "end_header") header += line + "\n";
    EXPECT_NE(header.find("element vertex " + std::to_string(mesh.points.size())), std::string::npos);
    EXPECT_NE(header.find("element face " + std::to_string(mesh.triangles.size())), std::string::npos);
    EXPECT_NE(header.find("property uchar red"), std::string::npos);
    const auto body = std::filesystem::file_size(file) - static_cast<size_t>(in.tellg());
    EXPECT_EQ(body, mesh.points.size() * 15 + mesh.triangles.size() * 13);
    float xyz[3];
    uint8_t rgb[3];
    in.read(reinterpret_cast<char*>(xyz), 12);
    in.read(reinterpret_cast<char*>(rgb), 3);
    EXPECT_NEAR(xyz[2], 1.0f, 0.005f);
    EXPECT_EQ(rgb[0], 10);
    EXPECT_EQ(rgb[1], 20);
    EXPECT_EQ(rgb[2], 30);
}

TEST(DccExport, GridsAreRegisteredTypesWithStandardNames)
{
    TempDir tmp;
    const Scene scene = fusedObliquePlane();
    const auto file = tmp.path / "dcc.vdb";
    exportDccVdb(scene, file);
    openvdb::MetaMap::Ptr meta;
    const openvdb::GridPtrVecPtr grids = readVdb(file, &meta);
    ASSERT_EQ(grids->size(), 4u);
    std::map<std::string, openvdb::GridBase::Ptr> byName;
    for (auto& g : *grids) byName[g->getName()] = g;
    ASSERT_TRUE(byName.count("surface") && byName.count("density") && byName.count("color") && byName.count("label"));
    EXPECT_EQ(byName["surface"]->type(), openvdb::FloatGrid::gridType());
    EXPECT_EQ(byName["surface"]->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(byName["density"]->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_EQ(byName["color"]->type(), openvdb::Vec3fGrid::gridType());
    EXPECT_EQ(byName["label"]->type(), openvdb::Int32Grid::gridType());
    for (auto& g : *grids) EXPECT_TRUE(openvdb::GridBase::isRegistered(g->type())) << g->type();
    auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(byName["density"]);
    for (auto it = density->cbeginValueOn(); it; ++it) {
        ASSERT_GE(*it, 0.0f);
        ASSERT_LE(*it, 1.0f);
    }
    // The fog is a shell inside the surface, not a flood-filled (unbounded) interior.
    EXPECT_GT(density->activeVoxelCount(), 0u);
    EXPECT_LE(density->activeVoxelCount(), byName["surface"]->activeVoxelCount());
    EXPECT_FALSE(density->tree().hasActiveTiles());
    auto label = openvdb::gridPtrCast<openvdb::Int32Grid>(byName["label"]);
    EXPECT_EQ(label->activeVoxelCount(), scene.activeVoxelCount());
    for (auto it = label->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, 0);
    ASSERT_TRUE(meta->getMetadata<openvdb::StringMetadata>("creator"));
    EXPECT_NE(meta->metaValue<std::string>("creator").find("vdbpaint"), std::string::npos);
    EXPECT_TRUE(meta->getMetadata<openvdb::StringMetadata>("vdbpaint_classes"));
}

TEST(Surface, LabelledSceneGivesLabelledVertices)
{
    Scene scene = vdbpaint::test::twoColourPlane();
    scene.label = scene.createLabelGrid("label");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it)
        scene.label->tree().setValueOn(it.getCoord(), it.getCoord().x() < 0 ? 1 : 2);
    const TriangleMesh mesh = extractTriangleMesh(scene);
    ASSERT_FALSE(mesh.points.empty());
    ASSERT_EQ(mesh.labels.size(), mesh.points.size());
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        if (mesh.points[i].x() < -0.02f) {
            ASSERT_EQ(mesh.labels[i], 1) << i;
        }
        if (mesh.points[i].x() > 0.02f) {
            ASSERT_EQ(mesh.labels[i], 2) << i;
        }
    }
    // An unlabelled scene has no per-vertex labels.
    scene.label.reset();
    EXPECT_TRUE(extractTriangleMesh(scene).labels.empty());
}
