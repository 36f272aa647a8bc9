// A correction (label/Labeling.h applyStroke): paint over voxels that mean-field gave another
// class, and the propagated labels are re-grown from the user labels.
#include "LabelFixtures.h"

#include "vdbpaint/label/Labeling.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

TEST(Correction, APaintOverAPropagatedLabelRegrowsTheLabels)
{
    // One colour: nothing stops the first stroke, which labels the whole plane.
    Scene scene = twoColourPlane({0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f});
    MeanFieldParams params;
    params.thetaSegment = 0.0;
    MeanFieldSolver solver(scene, params);
    applyStroke(scene, solver, paintAt(1, -0.2, 0.0));
    ASSERT_TRUE(solveToConvergence(solver, 400).converged);
    solver.writeLabels();
    ASSERT_GT(halfFraction(scene, false, 1), 0.99);
    // A dab of class 2 on the right, where mean-field said 1: the two now share the plane.
    applyStroke(scene, solver, paintAt(2, 0.2, 0.0));
    ASSERT_TRUE(solveToConvergence(solver, 400).converged);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, true, 1), 0.9);
    EXPECT_GT(halfFraction(scene, false, 2), 0.9);
}

TEST(Correction, TheResultDoesNotDependOnTheOrderOfTheStrokes)
{
    const auto labelInRounds = [](bool swap) {
        Scene scene = twoColourPlane({0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f});
        MeanFieldParams params;
        params.thetaSegment = 0.0;
        MeanFieldSolver solver(scene, params);
        applyStroke(scene, solver, paintAt(swap ? 2 : 1, swap ? 0.2 : -0.2, 0.0));
        solveToConvergence(solver, 400);
        applyStroke(scene, solver, paintAt(swap ? 1 : 2, swap ? -0.2 : 0.2, 0.0));
        solveToConvergence(solver, 400);
        solver.writeLabels();
        return scene;
    };
    const Scene a = labelInRounds(false), b = labelInRounds(true);
    int differ = 0;
    for (auto it = a.label->cbeginValueOn(); it; ++it) differ += *it != b.label->tree().getValue(it.getCoord());
    EXPECT_LT(double(differ) / double(a.label->activeVoxelCount()), 0.02);
}

} // namespace
