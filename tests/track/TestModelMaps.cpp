#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/track/internal/ModelMaps.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const Eigen::Vector3d kCentre(0, 0, 1.0);
const Pose kView = lookAt({0.05, -0.03, 0}, kCentre, {0, -1, 0});

constexpr double kRadius = 0.25, kWallDepth = 1.6;

struct Surface {
    Eigen::Vector3d point, normal;
};

/// Where the ray from @a o along @a d meets the sphere, or else the wall behind it.
Surface trueSurface(const Eigen::Vector3d& o, const Eigen::Vector3d& d)
{
    if (const auto t = sphereHit(kCentre, kRadius)(o, d)) {
        const Eigen::Vector3d p = o + *t * d;
        return {p, (p - kCentre).normalized()};
    }
    return {o + *planeHit({0, 0, 1}, kWallDepth)(o, d) * d, Eigen::Vector3d(0, 0, -1)};
}

/// A sphere in front of a wall, fused from the view.
Scene fusedSphereAndWall()
{
    const auto both = [](const Eigen::Vector3d& o, const Eigen::Vector3d& d) -> std::optional<double> {
        return (trueSurface(o, d).point - o).norm();
    };
    return fusedCentimetreScene({renderFrame(testCamera(), kView, both)});
}

} // namespace

TEST(ModelMaps, EachPixelHoldsAPointOnTheSurfaceItsRaySees)
{
    const Scene scene = fusedSphereAndWall();
    const Intrinsics k = testCamera(160, 120);
    VisibleSurface surface;
    internal::ModelSplatter splatter;
    const auto& levels = splatter.splat(surface.extract(scene, k, kView, {0.2, 4.0}), k, kView, scene.voxelSize(), 3);
    ASSERT_EQ(levels.size(), 3u);
    EXPECT_EQ(levels[2].points.cols, 40);
    int pixels = 0, covered = 0, withNormal = 0, onPlane = 0;
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
            const Eigen::Vector3d ray = Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalized();
            const Surface truth = trueSurface(kView.translation(), kView.linear() * ray);
            ++pixels;
            const cv::Vec3f p = levels[0].points.at<cv::Vec3f>(v, u), n = levels[0].normals.at<cv::Vec3f>(v, u);
            if (std::isnan(p[0])) continue;
            ++covered;
            if (std::isnan(n[0])) continue; // a depth edge
            ++withNormal;
            EXPECT_NEAR(cv::norm(n), 1.0, 1e-4);
            EXPECT_LT(n.dot(p), 0.0f) << "a normal facing away from the camera";
            // Distance from the true tangent plane where the pixel's ray meets the surface.
            const Eigen::Vector3d world = kView * Eigen::Vector3d(p[0], p[1], p[2]);
            onPlane += std::abs(truth.normal.dot(world - truth.point)) < 0.003;
        }
    EXPECT_GE(covered, 0.99 * pixels);
    EXPECT_GE(withNormal, 0.9 * pixels);
    EXPECT_GE(onPlane, 0.97 * withNormal);
}

TEST(ModelMaps, TheSameMapsWhateverTheThreadCount)
{
    const Scene scene = fusedSphereAndWall();
    const Intrinsics k = testCamera(160, 120);
    auto depth = [&](size_t threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        VisibleSurface surface;
        internal::ModelSplatter splatter;
        return internal::levelDepth(splatter.splat(surface.extract(scene, k, kView, {0.2, 4.0}), k, kView, 0.01, 1)[0]);
    };
    const cv::Mat one = depth(1), two = depth(2);
    EXPECT_EQ(cv::countNonZero(one != two), 0);
}
