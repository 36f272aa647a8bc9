#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/render/RayCaster.h"
#include "vdbpaint/render/SurfacePoints.h"
#include "vdbpaint/scene/SdfGradient.h"

#include <openvdb/tree/LeafManager.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const Eigen::Vector3d kCentre(0, 0, 1.2);
constexpr double kRadius = 0.3;

/// A sphere fused from the front and from 25 degrees to either side, 1 cm voxels.
Scene fusedSphere()
{
    std::vector<RgbdFrame> frames;
    for (double degrees : {0.0, -25.0, 25.0}) {
        const double a = degrees * M_PI / 180.0;
        const Eigen::Vector3d eye = kCentre + 1.2 * Eigen::Vector3d(std::sin(a), 0, -std::cos(a));
        frames.push_back(renderFrame(testCamera(), lookAt(eye, kCentre, {0, -1, 0}), sphereHit(kCentre, kRadius)));
    }
    return fusedCentimetreScene(frames);
}

const Pose kFront = lookAt({0, 0, 0}, kCentre, {0, -1, 0});

double median(std::vector<double> v)
{
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

/// The points of the file comment of SurfacePoints.h, voxel by voxel through accessors, in the
/// same order (leaf, then voxel): what the extraction's per-leaf shortcuts must give.
std::vector<SurfacePoint> referencePoints(const Scene& scene, double bandVoxels)
{
    const float band = float(bandVoxels * scene.voxelSize());
    const openvdb::Vec3d o = scene.indexOrigin();
    const openvdb::FloatGrid::ConstAccessor sdf = scene.sdf->getConstAccessor();
    const openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    std::vector<SurfacePoint> points;
    for (size_t i = 0; i < leaves.leafCount(); ++i)
        for (auto it = leaves.leaf(i).cbeginValueOn(); it; ++it) {
            const float s = *it;
            if (std::abs(s) > band) continue;
            const openvdb::Vec3f g = bandSdfGradient(sdf, it.getCoord(), s);
            const float g2 = g.lengthSqr();
            const openvdb::Vec3f step = g * (s / g2);
            if (!(g2 > 0.0f) || step.lengthSqr() > 1.5f * 1.5f) continue; // SurfacePoints.cpp's longest step
            const openvdb::Coord ijk = it.getCoord();
            const Eigen::Vector3d index(ijk.x() - step.x(), ijk.y() - step.y(), ijk.z() - step.z());
            const Eigen::Vector3d world = Eigen::Vector3d(o.x(), o.y(), o.z()) + scene.voxelSize() * index;
            const Eigen::Vector3d normal = Eigen::Vector3d(g.x(), g.y(), g.z()) / std::sqrt(double(g2));
            std::array<uint8_t, 3> rgb{};
            const openvdb::Vec3f c = scene.color->getConstAccessor().getValue(ijk);
            for (int k = 0; k < 3; ++k) rgb[size_t(k)] = uint8_t(std::clamp(c[k] * 255.0f + 0.5f, 0.0f, 255.0f));
            points.push_back({world.cast<float>(), normal.cast<float>(), ijk, rgb});
        }
    return points;
}

} // namespace

TEST(SurfacePoints, EachObservedVoxelNearTheZeroCrossingGivesItsNewtonStep)
{
    const Scene scene = fusedSphere();
    ASSERT_TRUE(scene.color);
    for (double band : {kSurfaceBandVoxels, kPictureBandVoxels}) {
        VisibleSurface surface(band);
        const auto& points = surface.extractAll(scene);
        const auto expected = referencePoints(scene, band);
        ASSERT_GT(expected.size(), 1000u);
        ASSERT_EQ(points.size(), expected.size()) << band;
        for (size_t i = 0; i < points.size(); ++i) {
            ASSERT_EQ(points[i].voxel, expected[i].voxel) << i;
            ASSERT_EQ(points[i].position, expected[i].position) << i;
            ASSERT_EQ(points[i].normal, expected[i].normal) << i;
            ASSERT_EQ(points[i].colour, expected[i].colour) << i;
        }
    }
}

TEST(SurfacePoints, LieOnTheFusedSphereAndFaceTheCamera)
{
    const Scene scene = fusedSphere();
    VisibleSurface surface;
    const auto& points = surface.extract(scene, testCamera(), kFront, {0.2, 4.0});
    ASSERT_GT(points.size(), 1000u);
    std::vector<double> distances, angles;
    for (const SurfacePoint& p : points) {
        const Eigen::Vector3d x = p.position.cast<double>(), radial = (x - kCentre).normalized();
        distances.push_back(std::abs((x - kCentre).norm() - kRadius));
        angles.push_back(std::acos(std::clamp(radial.dot(p.normal.cast<double>()), -1.0, 1.0)) * 180.0 / M_PI);
        EXPECT_NEAR(p.normal.norm(), 1.0f, 1e-4f);
        ASSERT_GT(p.normal.cast<double>().dot(kFront.translation() - x), 0.0) << "a point facing away";
    }
    EXPECT_LT(median(distances), 0.001);           // metres
    EXPECT_LT(*std::max_element(distances.begin(), distances.end()), 0.005);
    EXPECT_LT(median(angles), 3.0);                // degrees
}

TEST(SurfacePoints, CoverEveryPixelTheRayCasterHitsAndNoOther)
{
    const Scene scene = fusedSphere();
    // At 80x60 a voxel spans less than a pixel: each hit pixel must hold a point's projection.
    const Intrinsics k = testCamera(80, 60);
    const RenderedView cast = rayCast(scene, k, kFront);
    cv::Mat count(k.height, k.width, CV_32SC1, cv::Scalar(0));
    VisibleSurface surface;
    for (const SurfacePoint& p : surface.extract(scene, k, kFront, {0.2, 4.0})) {
        const Eigen::Vector3d q = kFront.inverse() * p.position.cast<double>();
        const int u = int(std::lround(k.fx * q.x() / q.z() + k.cx)), v = int(std::lround(k.fy * q.y() / q.z() + k.cy));
        ASSERT_TRUE(u >= 0 && v >= 0 && u < k.width && v < k.height) << "a point outside the image";
        ++count.at<int32_t>(v, u);
    }
    int hits = 0, covered = 0, elsewhere = 0;
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
            const bool hit = cast.depth.at<float>(v, u) > 0.0f, point = count.at<int32_t>(v, u) > 0;
            hits += hit;
            covered += hit && point;
            elsewhere += !hit && point;
        }
    ASSERT_GT(hits, 500);
    EXPECT_GE(covered, 0.98 * hits);
    EXPECT_LE(elsewhere, 0.03 * hits); // the silhouette's pixels, which a ray may just miss
}

TEST(SurfacePoints, TheSameListWhateverTheThreadCount)
{
    const Scene scene = fusedSphere();
    auto extract = [&](size_t threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        VisibleSurface surface;
        return surface.extract(scene, testCamera(), kFront, {0.2, 4.0});
    };
    const auto one = extract(1), two = extract(2);
    ASSERT_EQ(one.size(), two.size());
    for (size_t i = 0; i < one.size(); ++i) {
        ASSERT_EQ(one[i].voxel, two[i].voxel) << i;
        ASSERT_EQ(one[i].position, two[i].position) << i;
    }
}

TEST(SurfacePoints, WithoutColourTheSamePointsComeBlack)
{
    const Scene scene = fusedSphere();
    ASSERT_TRUE(scene.color);
    VisibleSurface coloured, plain(kSurfaceBandVoxels, false);
    const std::vector<SurfacePoint>& one = coloured.extract(scene, testCamera(), kFront, {0.2, 4.0});
    const std::vector<SurfacePoint>& two = plain.extract(scene, testCamera(), kFront, {0.2, 4.0});
    ASSERT_FALSE(one.empty());
    ASSERT_EQ(one.size(), two.size());
    const std::array<uint8_t, 3> black{};
    EXPECT_TRUE(std::any_of(one.begin(), one.end(), [&](const SurfacePoint& p) { return p.colour != black; }));
    for (size_t i = 0; i < one.size(); ++i) {
        ASSERT_EQ(one[i].voxel, two[i].voxel) << i;
        ASSERT_EQ(one[i].position, two[i].position) << i;
        ASSERT_EQ(one[i].normal, two[i].normal) << i;
        ASSERT_EQ(two[i].colour, black) << i;
    }
}

TEST(SurfacePoints, NoneBehindTheCameraBeyondTheRangeOrFromBehindTheSurface)
{
    const Scene scene = fusedSphere();
    VisibleSurface surface;
    EXPECT_TRUE(surface.extract(scene, testCamera(), lookAt({0, 0, 0}, {0, 0, -1}, {0, -1, 0}), {0.2, 4.0}).empty());
    EXPECT_TRUE(surface.extract(scene, testCamera(), kFront, {0.2, 0.5}).empty());
    // From inside the sphere every observed point faces away (the ray caster sees nothing either).
    EXPECT_TRUE(surface.extract(scene, testCamera(), lookAt(kCentre, kCentre + Eigen::Vector3d(0, 0, -1), {0, -1, 0}),
                                {0.05, 4.0}).empty());
}
