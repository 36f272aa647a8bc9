// The geometric context on an analytic closed room with a table: footprint distance and the local
// shape of floor, wall and table blocks.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/GeometricContext.h"

#include "RoomFixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const Eigen::Vector3d kRoomSize(3.0, 2.4, 2.5);
const Block kTable{{1.2, 0.9, 0.0}, {1.8, 1.5, 0.7}};

GeometricContextParams threeScales()
{
    GeometricContextParams p;
    p.blockLeaves = {1, 3, 5};
    return p;
}

struct ContextRoom {
    Scene scene = room(kRoomSize, {kTable}, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), true);
    SceneFrame frame = estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1));
    GeometricContext context{scene, frame, threeScales()};

    std::vector<float> at(double x, double y, double z) const
    {
        std::vector<float> v(size_t(context.dimension()));
        context.values(openvdb::Coord(int(std::lround(x / kRoomVoxel)), int(std::lround(y / kRoomVoxel)), int(std::lround(z / kRoomVoxel))), v.data());
        return v;
    }
};

const ContextRoom& contextRoom()
{
    static const ContextRoom r;
    return r;
}

constexpr int kShape = GeometricContext::kShapeValues;
constexpr int kRoom = 3 * kShape; // the room values after three block scales

} // namespace

TEST(GeometricContext, FootprintDistanceIsSmallAtTheWallsAndGrowsInside)
{
    const ContextRoom& r = contextRoom();
    const float wall = r.at(0.0, 1.2, 1.2)[kRoom];
    const float table = r.at(1.5, 1.2, 0.7)[kRoom];
    EXPECT_LT(wall, 0.11f);
    EXPECT_NEAR(table, 1.2f, 0.1f); // the table's centre is 1.2 m from the nearest wall (y)
}

TEST(GeometricContext, LocalShapeTellsFloorFromWallAndTableEdge)
{
    const ContextRoom& r = contextRoom();
    const std::vector<float> floor = r.at(0.6, 1.9, 0.0), wall = r.at(0.0, 1.2, 1.2);
    EXPECT_GT(floor[1], 0.8f);             // planar at 16 cm
    EXPECT_GT(floor[3], 0.95f);            // its normal is up
    EXPECT_GT(floor[5], 0.95f);            // and so are the surface normals
    EXPECT_GT(wall[1], 0.8f);
    EXPECT_LT(wall[3], 0.1f);              // a vertical plane
    EXPECT_NEAR(wall[5], 0.0f, 0.05f);
    EXPECT_GT(wall[4], 0.03f);             // spread along up
    const std::vector<float> edge = r.at(1.2, 1.2, 0.7); // the table top's edge: two planes meet
    EXPECT_GT(edge[kShape + 2], floor[kShape + 2]);      // more scattered at 48 cm than the floor
}

TEST(GeometricContext, RefusesBadParametersAndGivesNaNWithoutSurface)
{
    const ContextRoom& r = contextRoom();
    GeometricContextParams even;
    even.blockLeaves = {2};
    EXPECT_THROW(GeometricContext(r.scene, r.frame, even), InputError);
    GeometricContextParams cell;
    cell.footprintCell = 0.0;
    EXPECT_THROW(GeometricContext(r.scene, r.frame, cell), InputError);
    const Scene empty(kRoomVoxel, kRoomTrunc);
    const GeometricContext none(empty, r.frame);
    std::vector<float> v(size_t(none.dimension()));
    none.values(openvdb::Coord(0), v.data());
    for (float x : v) EXPECT_TRUE(std::isnan(x));
}
