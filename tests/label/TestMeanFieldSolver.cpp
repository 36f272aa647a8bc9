#include "LabelFixtures.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

#include <memory>
#include <sstream>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Brush strokes across the left (red) and the right (blue) half.
Stroke strokeOnLeft(int classId)
{
    Stroke s = paintAt(classId, -0.2, -0.2);
    s.points.emplace_back(-0.1, 0.2, 0.0);
    return s;
}
Stroke strokeOnRight(int classId)
{
    Stroke s = paintAt(classId, 0.15, 0.2);
    s.points.emplace_back(0.2, -0.2, 0.0);
    return s;
}

/// With a background cost well above the support across a colour edge, a lone stroke stops there
/// (the default, tuned for scenes where every object gets strokes, lets it run on).
MeanFieldParams paramsFor(MeanFieldMethod method)
{
    MeanFieldParams p;
    p.method = method;
    p.thetaBackground = 5.5;
    return p;
}

} // namespace

class MeanFieldBothMethods : public ::testing::TestWithParam<MeanFieldMethod> {};

TEST(ClassDistribution, PacksFourClassesIntoOneInt64)
{
    ClassDistribution d;
    d.classes = {7, 255, 0, 3};
    d.quanta = {200, 40, 10, 5};
    const ClassDistribution back = ClassDistribution::unpack(d.pack());
    EXPECT_EQ(back.classes, d.classes);
    EXPECT_EQ(back.quanta, d.quanta);
    EXPECT_EQ(back.count(), 4);
    EXPECT_EQ(back.top(), 7);
    EXPECT_EQ(ClassDistribution::unpack(0).top(), -1);
    EXPECT_EQ(ClassDistribution::unpack(ClassDistribution::certain(9)).probability(0), 1.0f);
}

TEST_P(MeanFieldBothMethods, OneStrokeSpreadsOverItsColourAndStopsAtTheEdge)
{
    Scene scene = twoColourPlane();
    MeanFieldSolver solver(scene, paramsFor(GetParam()));
    applyStroke(scene, solver, strokeOnLeft(1));
    const ConvergenceStats stats = solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_TRUE(stats.converged);
    EXPECT_GT(halfFraction(scene, true, 1), 0.95);  // the red half is labelled red
    EXPECT_GT(halfFraction(scene, false, 0), 0.95); // the blue half stays background
}

TEST_P(MeanFieldBothMethods, TwoStrokesMeetAtTheColourEdge)
{
    Scene scene = twoColourPlane();
    MeanFieldSolver solver(scene, paramsFor(GetParam()));
    applyStroke(scene, solver, strokeOnLeft(1));
    applyStroke(scene, solver, strokeOnRight(2));
    solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, true, 1), 0.95);
    EXPECT_GT(halfFraction(scene, false, 2), 0.95);
    // The boundary lies on the colour edge, within a voxel.
    for (int y = -kPlaneHalfWidth + 5; y < kPlaneHalfWidth - 5; y += 5) {
        EXPECT_EQ(surfaceLabel(scene, -2, y), 1) << y;
        EXPECT_EQ(surfaceLabel(scene, 1, y), 2) << y;
    }
}

INSTANTIATE_TEST_SUITE_P(Methods, MeanFieldBothMethods, ::testing::Values(MeanFieldMethod::Reference, MeanFieldMethod::Fast),
                         [](const auto& info) { return info.param == MeanFieldMethod::Fast ? "Fast" : "Reference"; });

TEST(MeanFieldSolver, WithoutColourEdgeTheLabelCrossesTheMiddle)
{
    // Same colour everywhere: the only edge is gone, so one stroke labels both halves.
    Scene scene = twoColourPlane({0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f});
    MeanFieldSolver solver(scene, paramsFor(MeanFieldMethod::Fast));
    applyStroke(scene, solver, strokeOnLeft(1));
    solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, false, 1), 0.9);
}

TEST(MeanFieldSolver, FastAgreesWithReference)
{
    Scene a = twoColourPlane(), b = twoColourPlane();
    MeanFieldSolver reference(a, paramsFor(MeanFieldMethod::Reference)), fast(b, paramsFor(MeanFieldMethod::Fast));
    EXPECT_GT(reference.stencilSize(), fast.stencilSize());
    for (Scene* s : {&a, &b}) {
        MeanFieldSolver& solver = s == &a ? reference : fast;
        applyStroke(*s, solver, strokeOnLeft(1));
        applyStroke(*s, solver, strokeOnRight(2));
        solveToConvergence(solver, 300);
        solver.writeLabels();
    }
    EXPECT_GT(halfFraction(a, true, 1), 0.95);
    EXPECT_GT(halfFraction(b, true, 1), 0.95);
    EXPECT_GT(halfFraction(a, false, 2), 0.95);
    EXPECT_GT(halfFraction(b, false, 2), 0.95);
    size_t agree = 0, total = 0;
    for (auto it = a.label->cbeginValueOn(); it; ++it, ++total) agree += b.label->tree().getValue(it.getCoord()) == *it;
    ASSERT_GT(total, 20000u);
    EXPECT_GE(double(agree) / total, 0.98);
}

TEST(MeanFieldSolver, ConvergedSolverSchedulesNothingAndRegionStepsStayLocal)
{
    Scene scene = twoColourPlane();
    MeanFieldSolver solver(scene, paramsFor(MeanFieldMethod::Fast));
    applyStroke(scene, solver, strokeOnLeft(1));
    solveToConvergence(solver, 300);
    // Run until no leaf changes any more; then nothing is scheduled.
    for (int i = 0; i < 50 && solver.step().leavesVisited > 0;) ++i;
    EXPECT_EQ(solver.step().leavesVisited, 0u);

    // A stroke far from the others: a region step around it visits only nearby leaves.
    const UserLabelEdit edit = applyStroke(scene, solver, paintAt(2, 0.2, 0.2, 0.02));
    ASSERT_FALSE(edit.changes.empty());
    openvdb::CoordBBox region = edit.bounds();
    region.expand(6);
    const MeanFieldStepStats local = solver.step(region);
    EXPECT_GT(local.leavesVisited, 0u);
    EXPECT_LT(local.leavesVisited, 30u);
}

TEST(MeanFieldSolver, UndoingTheStrokeUndoesItsLabels)
{
    Scene scene = twoColourPlane();
    MeanFieldSolver solver(scene, paramsFor(MeanFieldMethod::Fast));
    const UserLabelEdit edit = applyStroke(scene, solver, strokeOnLeft(1));
    solveToConvergence(solver, 300);
    solver.writeLabels();
    ASSERT_GT(halfFraction(scene, true, 1), 0.95);
    undoStroke(scene, solver, edit);
    solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, true, 0), 0.95);
    redoStroke(scene, solver, edit);
    solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, true, 1), 0.95);
}

TEST(MeanFieldSolver, UserLabelsAreClampedAndQPersistsThroughSave)
{
    Scene scene = twoColourPlane();
    MeanFieldSolver solver(scene, paramsFor(MeanFieldMethod::Fast));
    applyStroke(scene, solver, strokeOnLeft(1));
    applyStroke(scene, solver, paintAt(2, -0.15, 0.0, 0.01)); // a blue dab inside the red region
    solveToConvergence(solver, 300);
    solver.writeLabels();
    EXPECT_EQ(scene.label->tree().getValue(openvdb::Coord(-15, 0, 0)), 2);
    EXPECT_EQ(scene.label->tree().getValue(openvdb::Coord(-25, 0, 0)), 1);

    // Q, user labels and classes survive a save; a solver on the loaded scene is already converged.
    TempDir dir;
    scene.save(dir.path / "labelled.vdb");
    Scene loaded = Scene::load(dir.path / "labelled.vdb");
    ASSERT_TRUE(loaded.labelQ && loaded.userLabel);
    EXPECT_EQ(loaded.classes.toText(), scene.classes.toText());
    MeanFieldSolver again(loaded, paramsFor(MeanFieldMethod::Fast));
    EXPECT_EQ(again.step().changedLabels, 0u);
}

TEST(MeanFieldSolver, RejectsBadParameters)
{
    Scene scene = twoColourPlane();
    MeanFieldParams p;
    p.radius = 0.001;
    EXPECT_THROW(MeanFieldSolver(scene, p), InputError);
    p = MeanFieldParams{};
    p.sigmaA = 0;
    EXPECT_THROW(MeanFieldSolver(scene, p), InputError);
}

TEST(MeanFieldSolver, VectorisedAndPortableMessagesGiveTheSameQ)
{
    // Nine classes painted in dabs 2 cm apart over a striped plane, so that neighbourhoods hold
    // many classes. Q must match bit for bit after every step, for stencils with and without a
    // partial last group of 8 offsets (40, 36, 122).
    const auto stripes = [](int x, int y) { return openvdb::Vec3f(0.1f * float((x + 40) % 7), 0.5f, 0.1f * float((y + 40) % 5)); };
    std::istringstream table("0 background\n1 a\n2 b\n3 c\n4 d\n5 e\n6 f\n7 g\n8 h\n9 i\n");
    const ClassTable classes = ClassTable::parse(table, "test classes");
    struct Case {
        MeanFieldMethod method;
        int stencil;
    };
    for (const Case c : {Case{MeanFieldMethod::Fast, 40}, Case{MeanFieldMethod::Fast, 36}, Case{MeanFieldMethod::Reference, 0}}) {
        std::vector<Scene> scenes;
        std::vector<std::unique_ptr<MeanFieldSolver>> solvers;
        for (int i = 0; i < 2; ++i) {
            scenes.push_back(colouredPlane(stripes));
            scenes.back().classes = classes;
        }
        for (int i = 0; i < 2; ++i) {
            MeanFieldParams p;
            p.method = c.method;
            if (c.stencil) p.fastStencilSize = c.stencil;
            else p.radius = 0.03; // the reference's 122 offsets: within the vector kernel's 128
            p.vectorised = i == 0;
            p.confidence = 2.0; // every voxel, every step
            solvers.push_back(std::make_unique<MeanFieldSolver>(scenes[i], p));
            for (int k = 0; k < 9; ++k) applyStroke(scenes[i], *solvers[i], paintAt(1 + k, -0.08 + 0.02 * k, 0.03 * (k % 3 - 1), 0.015));
        }
        EXPECT_FALSE(solvers[1]->vectorisedMessages());
        if (!solvers[0]->vectorisedMessages()) {
            GTEST_SKIP() << "this CPU has no AVX-512 BW: only the portable kernel runs";
        }
        size_t manyClasses = 0;
        for (int step = 0; step < 12; ++step) {
            solvers[0]->step();
            solvers[1]->step();
            for (auto a = scenes[0].labelQ->tree().cbeginLeaf(); a; ++a) {
                const auto* b = scenes[1].labelQ->tree().probeConstLeaf(a->origin());
                ASSERT_NE(b, nullptr);
                for (int n = 0; n < 512; ++n) {
                    ASSERT_EQ(a->getValue(n), b->getValue(n)) << "step " << step << " voxel " << a->offsetToGlobalCoord(n);
                    manyClasses += ClassDistribution::unpack(a->getValue(n)).count() == ClassDistribution::kSlots;
                }
            }
        }
        EXPECT_GT(manyClasses, 100u); // the dabs did mix: many voxels list four classes
    }
}
