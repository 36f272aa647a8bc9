#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/core/Palette.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/render/RayCaster.h"

#include <gtest/gtest.h>

#include <sstream>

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

TEST(RayCaster, LabelImageUsesTheClassTableColours)
{
    Scene scene(0.01, 0.04);
    const Pose pose = lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0});
    TsdfIntegrator(scene, FusionParams{}).integrate(renderFrame(testCamera(), pose, planeHit({0, 0, 1}, 1.0)));
    std::istringstream table("1 chair 10 200 30\n");
    scene.classes = ClassTable::parse(table, "test");
    scene.label = scene.createLabelGrid("label");
    scene.label->tree().topologyUnion(scene.sdf->tree());
    scene.label->tree().voxelizeActiveTiles();
    for (auto it = scene.label->tree().beginValueOn(); it; ++it) it.setValue(it.getCoord().x() < 0 ? 1 : 9);
    const RenderedView view = rayCast(scene, testCamera(160, 120), pose, scene.label.get());
    // Left half: class 1, coloured as the table says; right half: class 9, not in the table.
    ASSERT_EQ(view.labelIds.at<int32_t>(60, 40), 1);
    EXPECT_EQ(view.label.at<cv::Vec3b>(60, 40), cv::Vec3b(10, 200, 30));
    ASSERT_EQ(view.labelIds.at<int32_t>(60, 120), 9);
    const auto fallback = defaultClassColor(9);
    EXPECT_EQ(view.label.at<cv::Vec3b>(60, 120), cv::Vec3b(fallback[0], fallback[1], fallback[2]));
}
