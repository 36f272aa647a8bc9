// The learning issue's figure: paint scene0000_00 with the simulated user, propagate, train the
// forest on the result, then label scene0000_01 (imported from its points and colours; its
// ground truth is used only to score) with the forest and mean-field (docs/performance.md, Learning).
#include "../TestData.h"

#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/eval/SimulatedUser.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/Training.h"
#include "vdbpaint/scene/ScanImport.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

Scene importScanNet(const char* name)
{
    Scene scene = importScan(readPly(sharedData() / "scannet-scene0000" / name), ImportParams{});
    scene.classes = ClassTable::read(sharedData() / "scannet-scene0000" / "nyu40-classes.txt");
    return scene;
}

} // namespace

TEST(ScanNetForest, ForestTrainedOnOneCaptureLabelsTheOther)
{
    VDBPAINT_REQUIRE_DATA("scannet-scene0000/scene0000_01.labels.ply");
    Scene painted = importScanNet("scene0000_00.labels.ply");
    {
        SimulatedUserParams user;
        user.pointsPerDab = 100;
        user.radius = 0.05;
        user.seed = 1;
        MeanFieldSolver solver(painted, MeanFieldParams{});
        for (const Stroke& s : simulateDabs(painted, user)) applyStroke(painted, solver, s);
        solveToConvergence(solver, 300);
        solver.writeLabels();
    }
    const TrainingParams training;
    TrainingReport report;
    const StreamingForest forest = trainForest({&painted}, {estimateSceneFrame(painted)}, training, &report);
    std::printf("trained on %zu samples of %d classes: %zu nodes, depth %d, %.2f ms per 5000 samples per tree\n", report.samples,
                report.classes, forest.nodeCount(), forest.depth(), report.msPer5000PerTree(forest.params().trees));

    Scene test = importScanNet("scene0000_01.labels.ply");
    const openvdb::Int32Grid::Ptr truth = test.gtLabel;
    test.gtLabel.reset(); // nothing downstream may see it
    test.gtInstance.reset();
    const VoxelOrientedPatch vop(test, estimateSceneFrame(test));
    // The forest learnt from class-balanced samples; the prior of its training labels turns its
    // P(x | l) back into P(l | x) (without: 0.416 here; the full prior: 0.522).
    const auto predictions = predictBand(test, vop, forest, nullptr, temperedPrior(forest.classPrior(), kPriorPower));
    const LabelScores forestOnly = evaluateLabels(*predictionLabels(*predictions, test), *truth);
    MeanFieldSolver solver(test, predictionSmoothingParams());
    blendPredictions(test, *predictions, 0.5f);
    solver.addUnarySource(std::make_shared<ForestUnaries>(predictions, static_cast<int>(test.classes.size()), kPredictionUnaryWeight));
    solveToConvergence(solver, 200);
    solver.writeLabels();
    const LabelScores smoothed = evaluateLabels(*test.label, *truth);
    std::printf("scene0000_01: forest %.3f, after mean-field %.3f (class-average %.3f -> %.3f)\n", forestOnly.overallAccuracy,
                smoothed.overallAccuracy, forestOnly.classAverageAccuracy, smoothed.classAverageAccuracy);
    // The issue asks for >= 0.60 after mean-field, and more than the forest alone; measured
    // 0.514 (forest) and 0.626 (after mean-field), docs/performance.md (Learning). Deterministic for the seed
    // and thread count.
    EXPECT_GE(forestOnly.overallAccuracy, 0.50);
    EXPECT_GE(smoothed.overallAccuracy, 0.60);
    EXPECT_GT(smoothed.overallAccuracy, forestOnly.overallAccuracy);
}
