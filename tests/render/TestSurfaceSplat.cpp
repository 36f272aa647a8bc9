#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/render/RayCaster.h"
#include "vdbpaint/render/SurfaceSplat.h"
#include "vdbpaint/render/SurfaceView.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const Eigen::Vector3d kSphereCentre(0, 0, 1.2);
const Pose kFrontView = lookAt({0, 0, 0}, kSphereCentre, {0, -1, 0});

/// A green sphere in front of a red wall, fused from the front, 1 cm voxels.
Scene fusedSphereAndWall()
{
    const auto sphere = sphereHit(kSphereCentre, 0.3);
    const auto wall = planeHit({0, 0, 1}, 1.8);
    const Intrinsics k = testCamera();
    RgbdFrame frame = renderFrame(k, kFrontView, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
        return sphere(o, d) ? sphere(o, d) : wall(o, d);
    });
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u)
            frame.color.at<cv::Vec3b>(v, u) = frame.depth.at<float>(v, u) < 1.5f ? cv::Vec3b(0, 255, 0) : cv::Vec3b(255, 0, 0);
    return fusedCentimetreScene({frame});
}

} // namespace

TEST(SurfaceSplat, TheViewMatchesTheRayCastOne)
{
    const Scene scene = fusedSphereAndWall();
    const Intrinsics k = testCamera(320, 240);
    constexpr int kEdge = 4;
    VisibleSurface surface(kPictureBandVoxels);
    const auto& points = surface.extractAll(scene);
    SurfaceSplat splat;
    splat.render(points, k, kFrontView, scene.voxelSize());
    const RenderedView splatted = splat.renderedView(points), cast = rayCast(scene, k, kFrontView);
    int both = 0, castOnly = 0, splatOnly = 0, sameDepth = 0, sameColour = 0;
    // The frame's edge is left out: rays that enter the fused band sideways there miss it.
    for (int v = kEdge; v < k.height - kEdge; ++v)
        for (int u = kEdge; u < k.width - kEdge; ++u) {
            const float a = splatted.depth.at<float>(v, u), b = cast.depth.at<float>(v, u);
            castOnly += b > 0 && a <= 0;
            splatOnly += a > 0 && b <= 0;
            if (a <= 0 || b <= 0) continue;
            ++both;
            sameDepth += std::abs(a - b) < 0.01f; // a voxel
            const cv::Vec3b ca = splatted.color.at<cv::Vec3b>(v, u), cb = cast.color.at<cv::Vec3b>(v, u);
            sameColour += (ca[1] > ca[0]) == (cb[1] > cb[0]);
        }
    ASSERT_GT(both, 0.85 * k.width * k.height);
    EXPECT_LT(castOnly + splatOnly, 0.01 * both) << castOnly << " only in the cast, " << splatOnly << " only splatted";
    EXPECT_GE(sameDepth, 0.98 * both);   // the sphere's silhouette may show the wall in one and not the other
    EXPECT_GE(sameColour, 0.98 * both);
    const SurfaceView view(scene, k, kFrontView, splatted);
    EXPECT_EQ(view.surfacePixels(), size_t(cv::countNonZero(splatted.depth)));
    // The point under the centre pixel is on the sphere's front, 0.9 m away.
    const auto hit = view.pick(160, 120);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z(), 0.9, 0.01);
}

TEST(SurfaceSplat, TheImageDoesNotDependOnTheThreadCount)
{
    const Scene scene = fusedSphereAndWall();
    const Intrinsics k = testCamera(160, 120);
    auto depth = [&](size_t threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        VisibleSurface surface;
        SurfaceSplat splat;
        splat.render(surface.extractAll(scene), k, kFrontView, scene.voxelSize());
        return splat.renderedView(surface.extractAll(scene)).depth;
    };
    const cv::Mat one = depth(1), two = depth(2);
    EXPECT_EQ(cv::countNonZero(one != two), 0);
}

TEST(SurfaceSplat, PointsFacingAwayAreNotDrawn)
{
    const Scene scene = fusedSphereAndWall();
    VisibleSurface surface;
    SurfaceSplat splat;
    // From behind the wall only the wall's back (and the sphere's unobserved back) would show.
    const Pose behind = lookAt({0, 0, 3.0}, kSphereCentre, {0, -1, 0});
    splat.render(surface.extractAll(scene), testCamera(160, 120), behind, scene.voxelSize());
    EXPECT_EQ(cv::countNonZero(splat.renderedView(surface.extractAll(scene)).depth), 0);
}
