// The segment-consistency term of the mean-field solver (label/internal/SegmentSupport.h): labels
// fill the surface segment they are painted in and stop at its border.
#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/Labeling.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A plane of one colour, whose segments are those of the two-colour plane (split at x = 0): the
/// pairwise kernels see no edge there, only the segment term does.
Scene uniformPlaneWithTwoSegments()
{
    Scene scene = twoColourPlane({0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f});
    scene.segment = segmentSurface(twoColourPlane(), SegmentationParams{});
    return scene;
}

/// Columns x in [from, to) whose surface voxels at y = 0 have label @a id, counted.
int columnsLabelled(const Scene& scene, int from, int to, int id)
{
    int n = 0;
    for (int x = from; x < to; ++x) n += surfaceLabel(scene, x, 0) == id;
    return n;
}

/// A dab far into the left half and one next to the edge in the right half.
Scene labelled(double thetaSegment)
{
    Scene scene = uniformPlaneWithTwoSegments();
    MeanFieldParams params;
    params.thetaSegment = thetaSegment;
    MeanFieldSolver solver(scene, params);
    applyStroke(scene, solver, paintAt(1, -0.25, 0.0));
    applyStroke(scene, solver, paintAt(2, 0.05, 0.0));
    EXPECT_TRUE(solveToConvergence(solver, 400).converged);
    solver.writeLabels();
    return scene;
}

TEST(SegmentTerm, LabelsStopAtTheSegmentBorder)
{
    const Scene scene = labelled(8.0);
    EXPECT_EQ(columnsLabelled(scene, -kPlaneHalfWidth, 0, 1), kPlaneHalfWidth);
    EXPECT_EQ(columnsLabelled(scene, 0, kPlaneHalfWidth, 2), kPlaneHalfWidth);
}

TEST(SegmentTerm, WithoutItALabelCrossesTheSegmentBorder)
{
    const Scene scene = labelled(0.0);
    EXPECT_GT(columnsLabelled(scene, -kPlaneHalfWidth, 0, 2), 0);
}

TEST(SegmentTerm, TheSolverSegmentsAVolumeWithoutSegments)
{
    Scene scene = twoColourPlane();
    MeanFieldParams params;
    params.thetaSegment = 8.0;
    MeanFieldSolver solver(scene, params);
    ASSERT_TRUE(scene.segment);
    EXPECT_NE(scene.segment->tree().getValue(openvdb::Coord(-5, 0, 0)), scene.segment->tree().getValue(openvdb::Coord(5, 0, 0)));
    Scene off = twoColourPlane();
    MeanFieldSolver withoutTerm(off, MeanFieldParams{});
    EXPECT_FALSE(off.segment);
}

TEST(SegmentTerm, RefusesANegativeWeight)
{
    Scene scene = twoColourPlane();
    MeanFieldParams params;
    params.thetaSegment = -1.0;
    EXPECT_THROW(MeanFieldSolver(scene, params), InputError);
}

} // namespace
