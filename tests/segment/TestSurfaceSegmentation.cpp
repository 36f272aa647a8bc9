// Tests for segment/SurfaceSegmentation.h: segments follow colour edges and concave creases, ids
// are deterministic, and bad parameters are refused.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include "../label/LabelFixtures.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <set>

namespace vdbpaint::test {
namespace {

int segmentAt(const openvdb::Int32Grid& segments, int x, int y, int z = 0) { return segments.tree().getValue(openvdb::Coord(x, y, z)); }

TEST(SurfaceSegmentation, SplitsATwoColourPlaneAtItsColourEdge)
{
    const Scene scene = twoColourPlane();
    SegmentationStats stats;
    const openvdb::Int32Grid::Ptr segments = segmentSurface(scene, SegmentationParams{}, &stats);
    EXPECT_EQ(segments->getName(), "segment");
    // The surface voxels are the three layers z = -1, 0, 1 (|sdf| <= one voxel).
    EXPECT_EQ(stats.surfaceVoxels, size_t(3 * 4 * kPlaneHalfWidth * kPlaneHalfWidth));
    EXPECT_EQ(segments->activeVoxelCount(), stats.surfaceVoxels);
    EXPECT_EQ(stats.segments, 2u);
    const int left = segmentAt(*segments, -10, 0), right = segmentAt(*segments, 10, 0);
    EXPECT_GT(left, 0);
    EXPECT_GT(right, 0);
    EXPECT_NE(left, right);
    EXPECT_EQ(segmentAt(*segments, -1, 5, 1), left);
    EXPECT_EQ(segmentAt(*segments, 0, -5, -1), right);
    EXPECT_EQ(segmentAt(*segments, 0, 0, 3), 0); // not a surface voxel
}

TEST(SurfaceSegmentation, WithoutAColourWeightAUniformPlaneIsOneSegment)
{
    const Scene scene = twoColourPlane();
    SegmentationParams params;
    params.colourWeight = 0.0;
    SegmentationStats stats;
    segmentSurface(scene, params, &stats);
    EXPECT_EQ(stats.segments, 1u);
}

TEST(SurfaceSegmentation, SplitsAtAConcaveCrease)
{
    const Scene scene = floorAndWall();
    SegmentationStats stats;
    const openvdb::Int32Grid::Ptr segments = segmentSurface(scene, SegmentationParams{}, &stats);
    const int floor = segmentAt(*segments, 25, 15, 0), wall = segmentAt(*segments, 0, 15, 25);
    EXPECT_GT(floor, 0);
    EXPECT_GT(wall, 0);
    EXPECT_NE(floor, wall);
}

TEST(SurfaceSegmentation, IdsDoNotDependOnTheThreadCount)
{
    const Scene scene = colouredPlane([](int x, int y) { return openvdb::Vec3f(float((x / 7) & 1), float((y / 5) & 1), 0.3f); });
    openvdb::Int32Grid::Ptr one, many;
    {
        tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
        one = segmentSurface(scene, SegmentationParams{});
    }
    many = segmentSurface(scene, SegmentationParams{});
    std::set<int> ids;
    for (auto it = many->cbeginValueOn(); it; ++it) {
        ASSERT_EQ(*it, one->tree().getValue(it.getCoord())) << it.getCoord();
        ids.insert(*it);
    }
    EXPECT_GT(ids.size(), 10u);
    EXPECT_EQ(*ids.begin(), 1);
    EXPECT_EQ(*ids.rbegin(), int(ids.size())); // dense ids 1..n
}

TEST(SurfaceSegmentation, SmallSegmentsAreMergedIntoANeighbour)
{
    // A 2 x 2 patch of another colour: below the minimum size, it joins the plane around it.
    const Scene scene = colouredPlane([](int x, int y) {
        return x >= 0 && x < 2 && y >= 0 && y < 2 ? openvdb::Vec3f(1, 0, 0) : openvdb::Vec3f(0, 0, 1);
    });
    SegmentationStats stats;
    segmentSurface(scene, SegmentationParams{}, &stats);
    EXPECT_EQ(stats.segments, 1u);
    SegmentationParams tiny;
    tiny.minVoxels = 1;
    segmentSurface(scene, tiny, &stats);
    EXPECT_EQ(stats.segments, 2u);
}

TEST(SurfaceSegmentation, RefusesBadParameters)
{
    const Scene scene = twoColourPlane();
    const auto fails = [&](auto edit) {
        SegmentationParams p;
        edit(p);
        EXPECT_THROW(segmentSurface(scene, p), InputError);
    };
    fails([](SegmentationParams& p) { p.threshold = 0; });
    fails([](SegmentationParams& p) { p.colourWeight = -1; });
    fails([](SegmentationParams& p) { p.convexFactor = 1.5; });
    fails([](SegmentationParams& p) { p.minVoxels = 0; });
}

} // namespace
} // namespace vdbpaint::test
