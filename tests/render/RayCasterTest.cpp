#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/render/RayCaster.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

TEST(RayCaster, RendersTheFusedPlaneAtItsDepth)
{
    Scene scene(0.01, 0.04);
    const Pose pose = lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0});
    TsdfIntegrator(scene, FusionParams{}).integrate(renderFrame(testCamera(), pose, planeHit({0, 0, 1}, 1.0), {0, 255, 0}));
    const RenderedView view = rayCast(scene, testCamera(160, 120), pose);
    EXPECT_NEAR(view.depth.at<float>(60, 80), 1.0f, 0.005f);
    EXPECT_GT(cv::countNonZero(view.depth), 160 * 120 * 0.8);
    const cv::Vec3b c = view.color.at<cv::Vec3b>(60, 80);
    EXPECT_EQ(c[1], 255);
    EXPECT_LT(c[0], 5);
    const cv::Vec3b n = view.normal.at<cv::Vec3b>(60, 80);  // world normal (0,0,-1) -> (127,127,0)
    EXPECT_NEAR(n[2], 0, 3);
    EXPECT_NEAR(n[0], 128, 3);
}

TEST(RayCaster, TheUnobservedBackOfTheBandIsNotASurface)
{
    Scene scene(0.01, 0.04);
    TsdfIntegrator(scene, FusionParams{}).integrate(
        renderFrame(testCamera(), lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), planeHit({0, 0, 1}, 1.0)));
    // From behind, rays enter the band through negative (behind-surface) values: no hit.
    const RenderedView view = rayCast(scene, testCamera(160, 120), lookAt({0, 0, 2}, {0, 0, 1}, {0, -1, 0}));
    EXPECT_EQ(cv::countNonZero(view.depth), 0);
}
