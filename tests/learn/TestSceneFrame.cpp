// Up vector and floor estimation on analytic rooms (exact signed distance of an open box seen
// from inside, with solid blocks on the floor), built voxel by voxel.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/SceneFrame.h"

#include "RoomFixtures.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const std::vector<Block> kFurniture = {{{0.3, 0.3, 0.0}, {0.9, 0.7, 0.45}}, {{1.2, 0.9, 0.0}, {1.7, 1.4, 0.8}}};

} // namespace

TEST(SceneFrame, RoomWithFloorAndWallsGivesUpZ)
{
    const Scene scene = room({2.0, 1.6, 1.0}, kFurniture, Eigen::Matrix3d::Identity(), {0.1, -0.3, 0.2});
    const SceneFrame frame = estimateSceneFrame(scene);
    EXPECT_TRUE(frame.upEstimated);
    EXPECT_GT(frame.surfaceVoxels, 10000u);
    EXPECT_GT(frame.up.dot(Eigen::Vector3f(0, 0, 1)), 0.9999f) << frame.up.transpose();
    EXPECT_NEAR(frame.floorHeight, 0.2f, 0.005f);
}

TEST(SceneFrame, TiltedRoomGivesTiltedUp)
{
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.35, Eigen::Vector3d(1.0, 0.5, 0.2).normalized()).toRotationMatrix();
    const Eigen::Vector3d origin(0.4, 0.1, -0.3);
    const Scene scene = room({2.0, 1.6, 1.0}, kFurniture, rotation, origin);
    const SceneFrame frame = estimateSceneFrame(scene);
    const Eigen::Vector3f expectedUp = (rotation * Eigen::Vector3d::UnitZ()).cast<float>();
    EXPECT_GT(frame.up.dot(expectedUp), std::cos(1.5f * float(M_PI) / 180.0f)) << frame.up.transpose();
    EXPECT_NEAR(frame.floorHeight, float(expectedUp.cast<double>().dot(origin)), 0.01f);
}

TEST(SceneFrame, RespectsAGivenUp)
{
    const Scene scene = room({2.0, 1.6, 1.0}, kFurniture, Eigen::Matrix3d::Identity(), {0.3, -0.1, 0.2});
    const SceneFrame z = estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 2));
    EXPECT_FALSE(z.upEstimated);
    EXPECT_EQ(z.up, Eigen::Vector3f(0, 0, 1));
    EXPECT_NEAR(z.floorHeight, 0.2f, 0.005f);
    // Up along +x: the "floor" is then the lowest large surface facing +x, the wall at x = 0.3.
    const SceneFrame x = estimateSceneFrame(scene, Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(x.up, Eigen::Vector3f(1, 0, 0));
    EXPECT_NEAR(x.floorHeight, 0.3f, 0.005f);
    EXPECT_THROW(estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 0)), InputError);
    EXPECT_THROW(estimateSceneFrame(scene, Eigen::Vector3f(0, std::nanf(""), 1)), InputError);
}

TEST(SceneFrame, FloorIsTheLowestLargePlaneNotTheLargest)
{
    // A 2 x 2 m floor mostly covered by a 1.6 x 1.6 m block 0.7 m high: its top (2.56 m^2) is
    // larger than the floor still seen (1.44 m^2), the floor is still the floor.
    const Scene scene = room({2.0, 2.0, 1.0}, {{{0.2, 0.2, 0.0}, {1.8, 1.8, 0.7}}});
    const SceneFrame frame = estimateSceneFrame(scene);
    EXPECT_GT(frame.up.z(), 0.9999f);
    EXPECT_NEAR(frame.floorHeight, 0.0f, 0.005f);
}

TEST(SceneFrame, SmallClutterBelowTheFloorIsIgnored)
{
    Scene scene = room({2.0, 1.6, 1.0}, kFurniture);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    for (int x = 20; x < 30; ++x)
        for (int y = 20; y < 30; ++y)
            for (int dz = -1; dz <= 1; ++dz) { // a 20 x 20 cm shelf 40 cm below the floor
                sdf.setValue({x, y, -20 + dz}, float(dz * kRoomVoxel));
                weight.setValue({x, y, -20 + dz}, 1.0f);
            }
    const SceneFrame frame = estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1));
    EXPECT_NEAR(frame.floorHeight, 0.0f, 0.005f);
}

TEST(SceneFrame, EmptySceneNeedsAGivenUp)
{
    const Scene scene(kRoomVoxel, kRoomTrunc);
    EXPECT_THROW(estimateSceneFrame(scene), InputError);
    const SceneFrame frame = estimateSceneFrame(scene, Eigen::Vector3f(0, 1, 0));
    EXPECT_EQ(frame.up, Eigen::Vector3f(0, 1, 0));
    EXPECT_EQ(frame.floorHeight, 0.0f);
    EXPECT_EQ(frame.surfaceVoxels, 0u);
}

TEST(SceneFrame, DeterministicWithAnyThreads)
{
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1.0, 0.0).normalized()).toRotationMatrix();
    const Scene scene = room({2.0, 1.6, 1.0}, kFurniture, rotation);
    SceneFrame one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = estimateSceneFrame(scene);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = estimateSceneFrame(scene);
    }
    EXPECT_EQ(one.up, two.up);
    EXPECT_EQ(one.floorHeight, two.floorHeight);
}

TEST(SceneFrame, ParseUpVector)
{
    EXPECT_EQ(parseUpVector("0,0,1"), Eigen::Vector3f(0, 0, 1));
    EXPECT_EQ(parseUpVector(" 0, 2, 0 "), Eigen::Vector3f(0, 1, 0));
    EXPECT_NEAR(parseUpVector("1,1,0").x(), std::sqrt(0.5f), 1e-6f);
    for (const char* bad : {"", "0,0", "0,0,0", "a,b,c", "1,2,3,4", "1;2;3", "0,0,1x", "nan,0,1"})
        EXPECT_THROW(parseUpVector(bad), InputError) << bad;
}
