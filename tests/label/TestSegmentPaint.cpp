// The snap brush's library part: the segments under a brush, and painting them whole.
#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/SegmentPaint.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;

namespace {

/// twoColourPlane() with hand-made segments: 1 for x < 0, 2 for x >= 0, over the surface voxels
/// (z = -1, 0, 1: |sdf| <= one voxel), and a stray id 1 off the surface.
Scene segmentedPlane()
{
    Scene scene = twoColourPlane();
    scene.segment = scene.createLabelGrid("segment");
    auto acc = scene.segment->getAccessor();
    for (int x = -kPlaneHalfWidth; x < kPlaneHalfWidth; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y)
            for (int z = -1; z <= 1; ++z) acc.setValueOn(Coord(x, y, z), x < 0 ? 1 : 2);
    acc.setValueOn(Coord(-5, 0, 3), 1); // |sdf| = 3 voxels: not a surface voxel
    return scene;
}

size_t labelled(const Scene& scene, int classId)
{
    size_t n = 0;
    if (scene.userLabel)
        for (auto it = scene.userLabel->cbeginValueOn(); it; ++it) n += *it == classId;
    return n;
}

Eigen::Vector3d world(double i, double j, double k) { return Eigen::Vector3d(i, j, k) * kPlaneVoxel; }

} // namespace

TEST(SegmentPaint, TheSegmentsUnderTheBrushAreThoseOfItsSurfaceVoxels)
{
    const Scene scene = segmentedPlane();
    EXPECT_EQ(segmentsUnderBrush(scene, 3 * kPlaneVoxel, {world(-10, 0, 0)}), (std::vector<int32_t>{1}));
    EXPECT_EQ(segmentsUnderBrush(scene, 3 * kPlaneVoxel, {world(-10, 0, 0), world(10, 0, 0)}), (std::vector<int32_t>{1, 2}));
    // The filter decides which voxels count, as for paintUserLabels.
    const VoxelFilter rightOnly = [](const Coord& ijk) { return ijk.x() >= 0; };
    EXPECT_EQ(segmentsUnderBrush(scene, 3 * kPlaneVoxel, {world(0, 0, 0)}, rightOnly), (std::vector<int32_t>{2}));
    EXPECT_TRUE(segmentsUnderBrush(scene, 3 * kPlaneVoxel, {world(0, 0, 20)}).empty()) << "no surface under the brush";
}

TEST(SegmentPaint, PaintsTheWholeSegmentsAndUndoRestoresWhatWasThere)
{
    Scene scene = segmentedPlane();
    // Earlier strokes: class 2 inside segment 1, class 1 inside segment 2.
    paintUserLabels(scene, 2, 2 * kPlaneVoxel, {world(-20, 0, 0)});
    paintUserLabels(scene, 1, 2 * kPlaneVoxel, {world(20, 0, 0)});
    const size_t earlierRed = labelled(scene, 1), earlierBlue = labelled(scene, 2);

    const UserLabelEdit edit = paintSegments(scene, 1, {1});
    // Every surface voxel (z = -1, 0, 1: |sdf| <= one voxel) of the left half, seen or not.
    const size_t leftSurface = size_t(kPlaneHalfWidth) * 2 * kPlaneHalfWidth * 3;
    EXPECT_EQ(labelled(scene, 1), leftSurface + earlierRed);
    EXPECT_EQ(labelled(scene, 2), 0u) << "the earlier class 2 stroke lay inside segment 1";
    EXPECT_EQ(edit.changes.size(), leftSurface);
    EXPECT_FALSE(scene.userLabel->tree().isValueOn(Coord(-5, 0, 3))) << "a segment voxel off the surface";
    EXPECT_EQ(scene.userLabel->tree().getValue(Coord(10, 0, 0)), 0) << "segment 2 untouched";
    for (size_t c = 1; c < edit.changes.size(); ++c) EXPECT_TRUE(edit.changes[c - 1].ijk < edit.changes[c].ijk);
    EXPECT_TRUE(paintSegments(scene, 1, {1}).changes.empty()) << "painting it again changes nothing";

    undo(scene, edit);
    EXPECT_EQ(labelled(scene, 1), earlierRed);
    EXPECT_EQ(labelled(scene, 2), earlierBlue);
    redo(scene, edit);
    EXPECT_EQ(labelled(scene, 1), leftSurface + earlierRed);
}

TEST(SegmentPaint, BadInputIsAClearError)
{
    Scene scene = segmentedPlane();
    EXPECT_TRUE(paintSegments(scene, 1, {}).changes.empty());
    EXPECT_TRUE(paintSegments(scene, 1, {42}).changes.empty()) << "an id no voxel has";
    EXPECT_THROW(paintSegments(scene, 0, {1}), InputError);
    EXPECT_THROW(paintSegments(scene, 9, {1}), InputError);
    EXPECT_THROW(segmentsUnderBrush(scene, 0.0, {world(0, 0, 0)}), InputError);
    scene.segment.reset();
    try {
        paintSegments(scene, 1, {1});
        FAIL() << "no segment grid";
    }
    catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("segment grid"), std::string::npos) << e.what();
    }
    EXPECT_THROW(segmentsUnderBrush(scene, 0.05, {world(0, 0, 0)}), InputError);
}

TEST(SegmentPaint, PaintsASegmentOfTheSurfaceSegmentation)
{
    Scene scene = twoColourPlane();
    scene.segment = segmentSurface(scene, SegmentationParams{});
    const std::vector<int32_t> ids = segmentsUnderBrush(scene, 2 * kPlaneVoxel, {world(-15, 0, 0)});
    ASSERT_EQ(ids.size(), 1u);
    paintSegments(scene, 2, ids);
    // The colour edge at x = 0 bounds the segment: the left half is painted far from the dab, the right is not.
    EXPECT_EQ(scene.userLabel->tree().getValue(Coord(-22, 20, 0)), 2);
    EXPECT_EQ(scene.userLabel->tree().getValue(Coord(15, 0, 0)), 0);
}
