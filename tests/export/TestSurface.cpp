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

/// A sphere of radius 0.3 m fused at 8 mm from 8 views around it.
Scene fusedSphere()
{
    const Eigen::Vector3d centre(0.2, -0.1, 0.5);
    Scene scene(0.008, 0.032);
    TsdfIntegrator integrator(scene, FusionParams{});
    for (int i = 0; i < 8; ++i) {
        const double a = i * 2.0 * M_PI / 8.0;
        const Eigen::Vector3d eye = centre + Eigen::Vector3d(1.2 * std::cos(a), 1.2 * std::sin(a), 0.3);
        integrator.integrate(renderFrame(testCamera(), lookAt(eye, centre), sphereHit(centre, 0.3)));
    }
    integrator.flush();
    return scene;
}

/// The zero crossings of @a surface against those of @a sdf along the edges between two voxels
/// active in both: how far apart they are (voxels) where both cross, and how many edges only one crosses.
struct CrossingComparison {
    std::vector<double> shifts;
    size_t onlyOne = 0;
};

CrossingComparison compareCrossings(const openvdb::FloatGrid& sdf, const openvdb::FloatGrid& surface)
{
    CrossingComparison out;
    auto a = sdf.getConstAccessor();
    auto b = surface.getConstAccessor();
    for (auto it = sdf.cbeginValueOn(); it; ++it) {
        float s0, s1;
        if (!b.probeValue(it.getCoord(), s0)) continue;
        for (int axis = 0; axis < 3; ++axis) {
            openvdb::Coord next = it.getCoord();
            next[axis] += 1;
            float f1;
            if (!a.probeValue(next, f1) || !b.probeValue(next, s1)) continue;
            const bool fused = (*it < 0) != (f1 < 0), redistanced = (s0 < 0) != (s1 < 0);
            if (fused != redistanced) ++out.onlyOne;
            if (fused && redistanced) out.shifts.push_back(std::abs(*it / (*it - f1) - s0 / (s0 - s1)));
        }
    }
    return out;
}

double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return 0.0;
    const auto at = v.begin() + static_cast<std::ptrdiff_t>(q * double(v.size() - 1));
    std::nth_element(v.begin(), at, v.end());
    return *at;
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

// The surface crosses zero where the fused distance does, on the very edges, and nowhere else
// between observed voxels (not at the back of the band either).
TEST(Surface, RedistancingKeepsTheFusedZeroCrossing)
{
    for (const Scene& scene : {fusedObliquePlane(), fusedSphere()}) {
        const openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);
        EXPECT_EQ(surface->activeVoxelCount(), scene.sdf->activeVoxelCount());
        const CrossingComparison c = compareCrossings(*scene.sdf, *surface);
        ASSERT_GT(c.shifts.size(), 1000u);
        EXPECT_EQ(c.onlyOne, 0u);
        EXPECT_LT(quantile(c.shifts, 0.5), 0.02) << "voxels";
        EXPECT_LT(quantile(c.shifts, 0.9), 0.15) << "voxels";
        const double voxel = scene.voxelSize();
        EXPECT_NEAR(medianGradientNear(*surface, static_cast<float>(voxel)), 1.0, 0.05);
        for (auto it = surface->cbeginValueOn(); it; ++it) ASSERT_LE(std::abs(*it), static_cast<float>(scene.truncation()));
    }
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
    ASSERT_EQ(grids->size(), 6u);
    std::map<std::string, openvdb::GridBase::Ptr> byName;
    for (auto& g : *grids) byName[g->getName()] = g;
    ASSERT_TRUE(byName.count("surface") && byName.count("density") && byName.count("color") && byName.count("label"));
    ASSERT_TRUE(byName.count("label_color") && byName.count("label_source"));
    EXPECT_EQ(byName["label_source"]->type(), openvdb::Int32Grid::gridType());
    EXPECT_EQ(byName["label_color"]->type(), openvdb::Vec3SGrid::gridType());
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
