#include "vdbpaint/scene/ZeroCrossing.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using openvdb::Coord;
using openvdb::Vec3d;

namespace {

/// The plane 0.6 x + 0.8 z = 2.3 (index space) as a field scaled by @a scale, active in a box.
openvdb::FloatGrid::Ptr planeField(double scale)
{
    auto grid = openvdb::FloatGrid::create(1.0f);
    for (int x = -8; x <= 8; ++x)
        for (int y = -8; y <= 8; ++y)
            for (int z = -8; z <= 8; ++z)
                grid->tree().setValueOn(Coord(x, y, z), static_cast<float>(scale * (0.6 * x + 0.8 * z - 2.3)));
    return grid;
}

} // namespace

TEST(ZeroCrossing, SampleAndGradientAreExactOnALinearField)
{
    const auto grid = planeField(0.5);
    const auto acc = grid->getConstAccessor();
    Vec3d g;
    const double v = sampleWithGradient(acc, Vec3d(1.25, -3.5, 0.75), g);
    EXPECT_NEAR(v, 0.5 * (0.6 * 1.25 + 0.8 * 0.75 - 2.3), 1e-6);
    EXPECT_NEAR(g.x(), 0.3, 1e-6);
    EXPECT_NEAR(g.y(), 0.0, 1e-6);
    EXPECT_NEAR(g.z(), 0.4, 1e-6);
}

TEST(ZeroCrossing, NewtonStepsLandOnTheFootPoint)
{
    // The field's scale does not matter: a flattened TSDF and a distance field cross at one place.
    for (double scale : {0.7, 1.0, 2.0}) {
        const auto grid = planeField(scale);
        const auto acc = grid->getConstAccessor();
        const Vec3d start(0.4, 2.0, -1.1);
        const std::optional<Vec3d> q = ontoZeroCrossing(acc, start);
        ASSERT_TRUE(q) << scale;
        EXPECT_NEAR(0.6 * q->x() + 0.8 * q->z(), 2.3, 1e-4) << scale;
        EXPECT_NEAR((*q - start).length(), std::abs(0.6 * 0.4 + 0.8 * -1.1 - 2.3), 1e-4) << scale;
    }
}

TEST(ZeroCrossing, InactiveCellsStopTheSteps)
{
    auto grid = planeField(1.0);
    // Switch off the voxels z = 2, beside which the foot point of the origin lies (z = 1.84).
    for (int x = -8; x <= 8; ++x)
        for (int y = -8; y <= 8; ++y) grid->tree().setValueOff(Coord(x, y, 2));
    const auto acc = grid->getConstAccessor();
    EXPECT_FALSE(cornersActive(acc, Vec3d(0.0, 0.0, 2.5)));
    EXPECT_FALSE(cornersActive(acc, Vec3d(0.0, 0.0, 1.5)));
    EXPECT_TRUE(cornersActive(acc, Vec3d(0.0, 0.0, 0.5)));
    EXPECT_FALSE(ontoZeroCrossing(acc, Vec3d(0.0, 0.0, 0.0)));
}
