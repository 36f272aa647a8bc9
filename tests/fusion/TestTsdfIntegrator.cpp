#include "AnalyticFrames.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/export/Surface.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>
#include <tbb/global_control.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

Scene fusedPlane(int frames = 5, double voxel = 0.01)
{
    Scene scene(voxel, 4 * voxel);
    TsdfIntegrator integrator(scene, FusionParams{});
    for (int i = 0; i < frames; ++i) {
        const Pose pose = lookAt({0.05 * i, 0.0, 0.0}, {0.05 * i, 0.0, 1.0}, {0, -1, 0});
        integrator.integrate(renderFrame(testCamera(), pose, planeHit({0, 0, 1}, 1.0)));
    }
    integrator.flush();
    return scene;
}

/// Asserts that @a a and @a b fused the same voxels to exactly the same sdf, weight and colour.
void expectSameVoxels(const Scene& a, const Scene& b)
{
    ASSERT_EQ(a.activeVoxelCount(), b.activeVoxelCount());
    auto sdf = b.sdf->getConstAccessor();
    auto weight = b.weight->getConstAccessor();
    auto color = b.color->getConstAccessor();
    for (auto it = a.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Coord& ijk = it.getCoord();
        ASSERT_TRUE(sdf.isValueOn(ijk));
        ASSERT_EQ(*it, sdf.getValue(ijk));
        ASSERT_EQ(a.weight->tree().getValue(ijk), weight.getValue(ijk));
        ASSERT_EQ(a.color->tree().getValue(ijk), color.getValue(ijk));
    }
}

} // namespace

TEST(TsdfIntegrator, PlaneZeroCrossingWithinHalfVoxel)
{
    const Scene scene = fusedPlane();
    const TriangleMesh mesh = extractTriangleMesh(scene);
    ASSERT_GT(mesh.points.size(), 1000u);
    for (const auto& p : mesh.points) ASSERT_NEAR(p.z(), 1.0, 0.5 * scene.voxelSize());
}

TEST(TsdfIntegrator, OnlyTheTruncationBandIsAllocated)
{
    const Scene scene = fusedPlane();
    const double leafDiag = 8 * scene.voxelSize() * std::sqrt(3.0);
    for (auto leaf = scene.sdf->tree().cbeginLeaf(); leaf; ++leaf) {
        const openvdb::Vec3d c = scene.sdf->indexToWorld(leaf->getNodeBoundingBox().getCenter());
        EXPECT_LT(std::abs(c.z() - 1.0), scene.truncation() + leafDiag);
    }
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d p = scene.sdf->indexToWorld(it.getCoord());
        EXPECT_LE(*it, scene.truncation() + 1e-6);
        EXPECT_GE(*it, -scene.truncation() - 1e-6);
        EXPECT_LE(p.z() - 1.0, scene.truncation() + scene.voxelSize());
    }
}

TEST(TsdfIntegrator, SphereFromSeveralViewsLandsWithinHalfVoxel)
{
    const double voxel = 0.008, radius = 0.3;
    const Eigen::Vector3d centre(0.2, -0.1, 0.5);
    Scene scene(voxel, 4 * voxel);
    TsdfIntegrator integrator(scene, FusionParams{});
    for (int i = 0; i < 8; ++i) {
        const double a = i * 2.0 * M_PI / 8.0;
        const Eigen::Vector3d eye = centre + Eigen::Vector3d(1.2 * std::cos(a), 1.2 * std::sin(a), 0.3);
        integrator.integrate(renderFrame(testCamera(), lookAt(eye, centre), sphereHit(centre, radius)));
    }
    const TriangleMesh mesh = extractTriangleMesh(scene);
    ASSERT_GT(mesh.points.size(), 2000u);
    double worst = 0;
    for (const auto& p : mesh.points)
        worst = std::max(worst, std::abs((Eigen::Vector3d(p.x(), p.y(), p.z()) - centre).norm() - radius));
    EXPECT_LT(worst, 0.5 * voxel);
}

TEST(TsdfIntegrator, WeightIsCappedAndColourAveraged)
{
    Scene scene(0.01, 0.04);
    FusionParams params;
    params.maxWeight = 10.0f;
    TsdfIntegrator integrator(scene, params);
    const Pose pose = lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0});
    for (int i = 0; i < 15; ++i) integrator.integrate(renderFrame(testCamera(), pose, planeHit({0, 0, 1}, 1.0), {255, 0, 0}));
    integrator.flush();
    float maxWeight = 0;
    for (auto it = scene.weight->cbeginValueOn(); it; ++it) maxWeight = std::max(maxWeight, *it);
    EXPECT_FLOAT_EQ(maxWeight, 10.0f);
    const openvdb::Vec3f c = scene.color->tree().getValue(openvdb::Coord(0, 0, 100));
    EXPECT_NEAR(c[0], 1.0f, 1e-4);
    EXPECT_NEAR(c[1], 0.0f, 1e-4);
    EXPECT_EQ(scene.color->activeVoxelCount(), scene.sdf->activeVoxelCount());
    EXPECT_EQ(scene.weight->activeVoxelCount(), scene.sdf->activeVoxelCount());
}

TEST(TsdfIntegrator, WeightsAndColoursReachTheSceneOnFlush)
{
    Scene scene(0.01, 0.04);
    TsdfIntegrator integrator(scene, FusionParams{});
    integrator.integrate(renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0), {30, 60, 90}));
    ASSERT_GT(scene.sdf->activeVoxelCount(), 1000u);
    EXPECT_EQ(scene.weight->activeVoxelCount(), 0u); // held by the integrator until flushed
    integrator.flush();
    ASSERT_EQ(scene.weight->activeVoxelCount(), scene.sdf->activeVoxelCount());
    ASSERT_EQ(scene.color->activeVoxelCount(), scene.sdf->activeVoxelCount());
    auto color = scene.color->getConstAccessor();
    for (auto it = scene.weight->cbeginValueOn(); it; ++it) {
        ASSERT_GE(*it, 0.05f);
        ASSERT_LE(*it, 1.0f);
        const openvdb::Vec3f c = color.getValue(it.getCoord());
        ASSERT_NEAR(c[0], 30 / 255.0f, 1e-4);
        ASSERT_NEAR(c[1], 60 / 255.0f, 1e-4);
        ASSERT_NEAR(c[2], 90 / 255.0f, 1e-4);
    }
}

TEST(TsdfIntegrator, ANewIntegratorContinuesFromTheScene)
{
    // Fusing 3 + 3 frames with two integrators in turn gives what one integrator gives for all 6.
    const auto frame = [](int i) {
        const Pose pose = lookAt({0.03 * i, 0.0, 0.0}, {0.03 * i, 0.0, 1.0}, {0, -1, 0});
        return renderFrame(testCamera(), pose, planeHit({0, 0, 1}, 1.0), {uint8_t(40 * i), 100, uint8_t(250 - 30 * i)});
    };
    Scene once(0.01, 0.04), twice(0.01, 0.04);
    {
        TsdfIntegrator integrator(once, FusionParams{});
        for (int i = 0; i < 6; ++i) integrator.integrate(frame(i));
    }
    for (int part = 0; part < 2; ++part) {
        TsdfIntegrator integrator(twice, FusionParams{});
        for (int i = 3 * part; i < 3 * part + 3; ++i) integrator.integrate(frame(i));
    }
    ASSERT_GT(once.activeVoxelCount(), 1000u);
    expectSameVoxels(once, twice);
}

TEST(TsdfIntegrator, MaxWeightAboveTheRecordRangeIsRejected)
{
    Scene scene(0.01, 0.04);
    FusionParams params;
    params.maxWeight = 300.0f;
    EXPECT_THROW(TsdfIntegrator(scene, params), InputError);
    params.maxWeight = 255.0f;
    EXPECT_NO_THROW(TsdfIntegrator(scene, params));
}

TEST(TsdfIntegrator, DepthOutsideTheRangeIsIgnored)
{
    Scene scene(0.01, 0.04);
    FusionParams params;
    params.maxDepth = 0.9;
    TsdfIntegrator integrator(scene, params);
    const IntegrationStats stats =
        integrator.integrate(renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0)));
    EXPECT_EQ(stats.voxelsUpdated, 0u);
    EXPECT_EQ(scene.activeVoxelCount(), 0u);
}

TEST(TsdfIntegrator, MismatchedColourIsAFrameError)
{
    Scene scene(0.01, 0.04);
    TsdfIntegrator integrator(scene, FusionParams{});
    RgbdFrame f = renderFrame(testCamera(), Pose::Identity(), planeHit({0, 0, 1}, 1.0));
    f.color = cv::Mat::zeros(10, 10, CV_8UC3);
    f.name = "frame-000007.depth.png";
    try {
        integrator.integrate(f);
        FAIL() << "expected FrameError";
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("frame-000007.depth.png"), std::string::npos);
    }
}

TEST(TsdfIntegrator, DeterministicAcrossRuns)
{
    const Scene a = fusedPlane(3), b = fusedPlane(3);
    ASSERT_EQ(a.activeVoxelCount(), b.activeVoxelCount());
    auto acc = b.sdf->getConstAccessor();
    for (auto it = a.sdf->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, acc.getValue(it.getCoord()));
}

TEST(TsdfIntegrator, IdenticalForAnyThreadCount)
{
    // Leaves are integrated by different tasks depending on the thread count; each voxel must
    // still see the same arithmetic.
    const auto fuse = [](int threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        const Eigen::Vector3d centre(0.0, 0.0, 1.0);
        Scene scene(0.006, 0.024);
        TsdfIntegrator integrator(scene, FusionParams{});
        for (int i = 0; i < 4; ++i) {
            const Eigen::Vector3d eye = centre + Eigen::Vector3d(0.8 * std::cos(i), 0.8 * std::sin(i), -0.6);
            integrator.integrate(renderFrame(testCamera(), lookAt(eye, centre), sphereHit(centre, 0.3), {40, 160, 220}));
        }
        integrator.flush();
        return scene;
    };
    const Scene one = fuse(1), several = fuse(4);
    ASSERT_GT(one.sdf->tree().leafCount(), 500u); // enough leaves to be split between tasks
    expectSameVoxels(one, several);
}

TEST(TsdfIntegrator, CarvingAlsoUpdatesFreeSpaceInBandLeaves)
{
    const RgbdFrame frame = renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0));
    Scene band(0.01, 0.03), carved(0.01, 0.03);
    FusionParams params;
    const size_t bandVoxels = TsdfIntegrator(band, params).integrate(frame).voxelsUpdated;
    params.carveFreeSpace = true;
    const size_t carvedVoxels = TsdfIntegrator(carved, params).integrate(frame).voxelsUpdated;
    EXPECT_GT(carvedVoxels, bandVoxels);
    auto bandAcc = band.sdf->getConstAccessor();
    size_t freeSpace = 0;
    for (auto it = carved.sdf->cbeginValueOn(); it; ++it) {
        if (bandAcc.isValueOn(it.getCoord())) continue;
        ++freeSpace;
        EXPECT_FLOAT_EQ(*it, 0.03f);  // truncated to +truncation in front of the surface
        EXPECT_LE(carved.sdf->indexToWorld(it.getCoord()).z(), 1.0 - 0.03 + 1e-4);
    }
    EXPECT_EQ(freeSpace, carvedVoxels - bandVoxels);
}
