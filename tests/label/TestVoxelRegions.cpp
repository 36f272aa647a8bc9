#include "vdbpaint/label/VoxelRegions.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using openvdb::Coord;

namespace {

/// A 20 x 10 sheet at z = 0: key 1 on x < 5, key 2 on x >= 5 except the unmarked column x = 12,
/// which splits key 2 into two regions of 70 voxels.
openvdb::Int32Grid::Ptr splitSheet()
{
    openvdb::Int32Grid::Ptr keys = openvdb::Int32Grid::create(0);
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 10; ++y) keys->tree().setValueOn(Coord(x, y, 0), x < 5 ? 1 : x == 12 ? 0 : 2);
    return keys;
}

/// The band around the sheet (z = -1..1), as an sdf's active voxels.
openvdb::FloatGrid::Ptr sheetExtent()
{
    openvdb::FloatGrid::Ptr extent = openvdb::FloatGrid::create(1.0f);
    extent->tree().fill(openvdb::CoordBBox(Coord(0, 0, -1), Coord(19, 9, 1)), 0.0f, true);
    extent->tree().voxelizeActiveTiles();
    return extent;
}

} // namespace

TEST(VoxelRegions, RegionsByKeyAndConnectivityWithTheirInteriorVoxels)
{
    const std::vector<VoxelRegion> regions = findVoxelRegions(*splitSheet(), sheetExtent().get());
    ASSERT_EQ(regions.size(), 3u);
    // Two of 70 voxels (ordered by interior coordinate), then the 50 of key 1. The interior is
    // the deepest voxel: 3 voxels from the column x = 5 (key 1 beside it) and x = 11 (x = 12 is
    // unmarked); among the deepest, the one nearest the centroid (8, 4.5), the smaller first.
    EXPECT_EQ(regions[0].key, 2);
    EXPECT_EQ(regions[0].voxels, 70u);
    EXPECT_DOUBLE_EQ(regions[0].weight, 70.0);
    EXPECT_EQ(regions[0].interior, Coord(8, 4, 0));
    EXPECT_DOUBLE_EQ(regions[0].depth, 3.0);
    EXPECT_EQ(regions[1].key, 2);
    EXPECT_EQ(regions[1].interior, Coord(16, 4, 0));
    EXPECT_EQ(regions[2].key, 1);
    EXPECT_EQ(regions[2].voxels, 50u);
    EXPECT_EQ(regions[2].interior, Coord(2, 4, 0));
    EXPECT_DOUBLE_EQ(regions[2].depth, 2.0);
}

TEST(VoxelRegions, WithoutAnExtentTheDomainEdgeIsNoBorder)
{
    // Only the unmarked column borders the region x = 13..19, so its deepest voxel is at the far edge.
    const std::vector<VoxelRegion> regions = findVoxelRegions(*splitSheet(), nullptr);
    ASSERT_EQ(regions.size(), 3u);
    EXPECT_EQ(regions[1].interior.x(), 19);
    EXPECT_DOUBLE_EQ(regions[1].depth, 6.0);
}

TEST(VoxelRegions, ARegionWithoutBorderTakesTheVoxelNearestItsCentroid)
{
    openvdb::Int32Grid::Ptr keys = openvdb::Int32Grid::create(0);
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 10; ++y) keys->tree().setValueOn(Coord(x, y, 0), 7);
    const std::vector<VoxelRegion> regions = findVoxelRegions(*keys, nullptr);
    ASSERT_EQ(regions.size(), 1u);
    EXPECT_EQ(regions[0].key, 7);
    EXPECT_EQ(regions[0].voxels, 200u);
    EXPECT_EQ(regions[0].interior, Coord(9, 4, 0)); // centroid (9.5, 4.5): four at equal distance, the smallest
    EXPECT_DOUBLE_EQ(regions[0].depth, 0.0);
}

TEST(VoxelRegions, WeightsRankAndEligibilityLimitsTheInterior)
{
    // The key-1 region made the heaviest; its interior may not be (2, 4, 0) nor its column.
    openvdb::FloatGrid::Ptr weights = openvdb::FloatGrid::create(0.0f);
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 10; ++y) weights->tree().setValueOn(Coord(x, y, 0), x < 5 ? 10.0f : 1.0f);
    const std::vector<VoxelRegion> regions =
        findVoxelRegions(*splitSheet(), sheetExtent().get(), weights.get(), [](const Coord& c) { return c.x() != 2; });
    ASSERT_EQ(regions.size(), 3u);
    EXPECT_EQ(regions[0].key, 1);
    EXPECT_DOUBLE_EQ(regions[0].weight, 500.0);
    EXPECT_EQ(regions[0].interior, Coord(1, 4, 0)); // x = 1 and 3 are one voxel deep; 1 is the smaller
    EXPECT_DOUBLE_EQ(regions[0].depth, 1.0);
    // A region with no eligible voxel is left out.
    EXPECT_EQ(findVoxelRegions(*splitSheet(), nullptr, nullptr, [](const Coord& c) { return c.x() >= 5; }).size(), 2u);
}
