// The sample's camera path changed by OrbitChange (sample --orbit-*): a second rendering of the
// same room from other viewpoints.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/sample/SyntheticScene.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::sample;

TEST(OrbitChange, ScalesLiftsAndTurnsTheOrbitAndStillLooksAtTheTarget)
{
    const SyntheticScene room = SyntheticScene::builtin();
    const std::vector<Pose> base = room.cameraPath(8);
    const std::vector<Pose> moved = room.cameraPath(8, OrbitChange{0.5, -0.3, 90.0});
    ASSERT_EQ(moved.size(), base.size());
    for (size_t i = 0; i < base.size(); ++i) {
        const Eigen::Vector3d b = base[i].translation(), m = moved[i].translation();
        EXPECT_NEAR(m.head<2>().norm(), 0.5 * b.head<2>().norm(), 1e-9) << i;
        EXPECT_NEAR(m.z(), b.z() - 0.3, 1e-9) << i;
        // A quarter turn further round: frame i sits where the base orbit's direction, rotated by 90 degrees, points.
        EXPECT_NEAR(std::atan2(m.y(), m.x()), std::atan2(b.x(), -b.y()), 1e-9) << i;
        // Both look at the same target (the view axis passes through it).
        const Eigen::Vector3d target(0.0, 0.0, 0.5);
        const Eigen::Vector3d toTarget = (target - m).normalized();
        EXPECT_GT(toTarget.dot(moved[i].linear().col(2)), 1.0 - 1e-9) << i;
    }
    EXPECT_TRUE(room.cameraPath(8, OrbitChange{}).front().isApprox(base.front()));
}

TEST(OrbitChange, InvalidChangesAreRejected)
{
    const SyntheticScene room = SyntheticScene::builtin();
    SampleOptions opts;
    opts.frames = 1;
    opts.width = 16;
    opts.height = 12;
    opts.orbit.radiusScale = 0.0;
    EXPECT_THROW(renderSampleFrame(room, opts, 0), InputError);
    opts.orbit = OrbitChange{1.0, std::nan(""), 0.0};
    EXPECT_THROW(renderSampleFrame(room, opts, 0), InputError);
    opts.orbit = OrbitChange{};
    EXPECT_NO_THROW(renderSampleFrame(room, opts, 0));
}
