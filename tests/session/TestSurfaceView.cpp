#include "SessionFixtures.h"

#include "vdbpaint/label/UserLabels.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

TEST(SurfaceView, PicksTheFrontFaceUnderAPixel)
{
    const Scene scene = slabScene();
    const SurfaceView view(scene, slabCamera(), slabPose());
    const auto hit = view.pick(79.5, 59.5);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z(), 0.0, 0.5 * kSlabVoxel);
    EXPECT_NEAR(hit->x(), 0.0, kSlabVoxel);
    EXPECT_FALSE(view.pick(-5, 10).has_value());   // outside the window
    EXPECT_GT(view.surfacePixels(), 160u * 120u / 2);
}

TEST(SurfaceView, ACoarseViewPicksTheSameSurface)
{
    const Scene scene = slabScene();
    const SurfaceView view(scene, slabCamera(), slabPose(), 4);
    EXPECT_EQ(view.scale(), 4);
    const auto hit = view.pick(100, 30);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z(), 0.0, 0.5 * kSlabVoxel);
    EXPECT_EQ(view.compose(scene, DisplayMode::Colour, {}).cols, 160);
}

TEST(SurfaceView, TheBrushPaintsOnlyTheVisibleFace)
{
    Scene scene = slabScene();
    const SurfaceView view(scene, slabCamera(), slabPose());
    const auto hit = view.pick(79.5, 59.5);
    ASSERT_TRUE(hit.has_value());
    // The slab is 3 cm thick, the brush 5 cm: without the view's filter the back face is painted too.
    Scene unfiltered = slabScene();
    paintUserLabels(unfiltered, 1, 0.05, {*hit});
    size_t backUnfiltered = 0;
    for (auto it = unfiltered.userLabel->cbeginValueOn(); it; ++it) backUnfiltered += it.getCoord().z() >= 2;
    ASSERT_GT(backUnfiltered, 0u) << "the fixture must be thin enough to test anything";

    const UserLabelEdit edit = paintUserLabels(scene, 1, 0.05, {*hit}, view.visibleVoxels(scene));
    ASSERT_FALSE(edit.changes.empty());
    for (const auto& c : edit.changes) EXPECT_LT(c.ijk.z(), 2) << c.ijk;
}

TEST(SurfaceView, ComposeShowsTheCurrentMpmClassThroughQ)
{
    Scene scene = slabScene();
    scene.labelQ = openvdb::Int64Grid::create(0);
    scene.labelQ->setTransform(scene.transform());
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it)
        if (std::abs(*it) < scene.truncation()) scene.labelQ->tree().setValueOn(it.getCoord(), ClassDistribution::certain(2));
    const SurfaceView view(scene, slabCamera(), slabPose());
    cv::Mat labels = view.compose(scene, DisplayMode::Labels, {});
    const cv::Vec3b centre = labels.at<cv::Vec3b>(60, 80);
    EXPECT_EQ(centre[0], 0);
    EXPECT_GT(centre[2], 150); // class 2 is blue, shaded by a face looking at the camera

    // Q changes in place: the same view shows the new class without ray-casting again.
    const Eigen::Vector3d p = *view.pick(80, 60);
    const openvdb::Coord seen = openvdb::Coord::round(scene.transform()->worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z())));
    scene.labelQ->tree().setValueOn(seen, ClassDistribution::certain(1));
    labels = view.compose(scene, DisplayMode::Labels, {});
    EXPECT_GT(labels.at<cv::Vec3b>(60, 80)[0], 150);
    std::bitset<256> hidden;
    hidden.set(1);
    const cv::Mat hiddenView = view.compose(scene, DisplayMode::Blend, hidden);
    const cv::Mat colour = view.compose(scene, DisplayMode::Colour, {});
    EXPECT_EQ(hiddenView.at<cv::Vec3b>(60, 80), colour.at<cv::Vec3b>(60, 80));
}

TEST(SurfaceView, TheSegmentsModeShowsOneColourPerSegmentOnceRelinked)
{
    Scene scene = slabScene();
    const SurfaceView before(scene, slabCamera(), slabPose());
    const cv::Vec3b grey = before.compose(scene, DisplayMode::Segments, {}).at<cv::Vec3b>(60, 40);
    EXPECT_EQ(grey[0], grey[2]) << "no segment grid: grey";
    // Segments 1 (x < 0) and 2 (x >= 0) over every band voxel.
    scene.segment = scene.createLabelGrid("segment");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) scene.segment->tree().setValueOn(it.getCoord(), it.getCoord().x() < 0 ? 1 : 2);
    SurfaceView view(scene, slabCamera(), slabPose(), 1, {}, false);
    view.relink(scene);
    const cv::Mat segments = view.compose(scene, DisplayMode::Segments, {});
    const cv::Vec3b left = segments.at<cv::Vec3b>(60, 40), otherLeft = segments.at<cv::Vec3b>(20, 20), right = segments.at<cv::Vec3b>(60, 120);
    EXPECT_LT(cv::norm(cv::Vec3i(left) - cv::Vec3i(otherLeft)), 15.0) << "one colour per segment (shaded): " << left << " " << otherLeft;
    EXPECT_GT(cv::norm(cv::Vec3i(left) - cv::Vec3i(right)), 30.0) << left << " " << right;
    EXPECT_NE(left, view.compose(scene, DisplayMode::Colour, {}).at<cv::Vec3b>(60, 40));
}
