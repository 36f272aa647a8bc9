// The forest issue's figures that fit the CI time: paint a scan with the simulated user
// (a dab per 200 ground-truth voxels, 5 cm, seed 1), propagate, train the forest on the result,
// then label the same scan and another capture of the room (imported from its points and colours;
// ground truth only scores) with the forest and mean-field (docs/learning.md, "What moved the
// figures").
#include "../TestData.h"

#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/eval/SimulatedUser.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/PredictionSmoothing.h"
#include "vdbpaint/learn/Training.h"
#include "vdbpaint/scene/ScanImport.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

Scene importScanNet(const char* set, const char* name)
{
    Scene scene = importScan(readPly(sharedData() / set / name), ImportParams{});
    scene.classes = ClassTable::read(sharedData() / set / "nyu40-classes.txt");
    return scene;
}

/// label's default weight of the geodesic prior (--theta-geo), which predict uses too.
constexpr double kPriorWeight = 2.0;

/// Paints @a scene with a dab per @a pointsPerDab ground-truth voxels and propagates (label).
void paintAndPropagate(Scene& scene, int pointsPerDab)
{
    SimulatedUserParams user;
    user.pointsPerDab = pointsPerDab;
    user.radius = 0.05;
    user.seed = 1;
    MeanFieldParams params;
    params.thetaGeodesic = kPriorWeight;
    MeanFieldSolver solver(scene, params);
    for (const Stroke& s : simulateDabs(scene, user)) applyStroke(scene, solver, s);
    solveToConvergence(solver, 300);
    solver.writeLabels();
}

StreamingForest trainOn(const Scene& painted)
{
    TrainingReport report;
    const StreamingForest forest = trainForest({&painted}, {estimateSceneFrame(painted)}, TrainingParams{}, &report);
    std::printf("trained on %zu samples of %d classes: %zu nodes, depth %d, %.2f ms per 5000 samples per tree\n", report.samples,
                report.classes, forest.nodeCount(), forest.depth(), report.msPer5000PerTree(forest.params().trees));
    return forest;
}

struct PredictionScores {
    LabelScores forest, final;
};

/// predict's path: forest_label, then eq. (14)'s blend and mean-field with the forest's unaries
/// (and, on the painted scan, the strokes' geodesic prior: learn/PredictionSmoothing.h).
PredictionScores predictAndScore(Scene& scene, const StreamingForest& forest, const openvdb::Int32Grid& truth)
{
    const VoxelOrientedPatch vop(scene, estimateSceneFrame(scene), vopParamsFromLayout(forest.featureLayout()));
    const auto predictions = predictBand(scene, vop, forest, nullptr, temperedPrior(forest.classPrior(), kPriorPower));
    PredictionScores scores;
    scores.forest = evaluateLabels(*predictionLabels(*predictions, scene), truth);
    const PredictionDefaults defaults = predictionDefaults(scene);
    MeanFieldParams params = predictionSmoothingParams();
    params.radius = defaults.radius;
    MeanFieldSolver solver(scene, params);
    blendPredictions(scene, *predictions, 0.5f);
    solver.addUnarySource(predictionUnaries(scene, predictions, defaults.unaryWeight, kPriorWeight, GeodesicParams{}));
    solveToConvergence(solver, 200);
    solver.writeLabels();
    scores.final = evaluateLabels(*scene.label, truth);
    return scores;
}

/// Another capture: its ground truth is moved out of the scene before anything sees it.
PredictionScores predictCapture(const char* set, const char* name, const StreamingForest& forest)
{
    Scene test = importScanNet(set, name);
    const openvdb::Int32Grid::Ptr truth = test.gtLabel;
    test.gtLabel.reset();
    test.gtInstance.reset();
    return predictAndScore(test, forest, *truth);
}

} // namespace

TEST(ScanNetForest, SameRoomAndItsRescan)
{
    VDBPAINT_REQUIRE_DATA("scannet-rooms/scene0003_01.labels.ply");
    Scene painted = importScanNet("scannet-rooms", "scene0003_00.labels.ply");
    paintAndPropagate(painted, 200);
    const double propagation = evaluateLabels(*painted.label, *painted.gtLabel).overallAccuracy;
    const StreamingForest forest = trainOn(painted);
    const openvdb::Int32Grid::Ptr truth = painted.gtLabel;
    const PredictionScores same = predictAndScore(painted, forest, *truth);
    const PredictionScores rescan = predictCapture("scannet-rooms", "scene0003_01.labels.ply", forest);
    std::printf("scene0003_00: propagation %.3f, forest %.3f, final %.3f; scene0003_01: forest %.3f, final %.3f\n", propagation,
                same.forest.overallAccuracy, same.final.overallAccuracy, rescan.forest.overallAccuracy, rescan.final.overallAccuracy);
    // The issue: forest_label >= 0.85 on the painted scan, the final labels above the
    // propagation, and >= 0.70 on the rescan (docs/learning.md). Deterministic for the seed and
    // thread count.
    EXPECT_GE(same.forest.overallAccuracy, 0.85);
    EXPECT_GT(same.final.overallAccuracy, propagation);
    EXPECT_GE(rescan.final.overallAccuracy, 0.70);
}

TEST(ScanNetForest, ForestTrainedOnOneCaptureLabelsTheOther)
{
    VDBPAINT_REQUIRE_DATA("scannet-scene0000/scene0000_01.labels.ply");
    Scene painted = importScanNet("scannet-scene0000", "scene0000_00.labels.ply");
    paintAndPropagate(painted, 100);
    const StreamingForest forest = trainOn(painted);
    const PredictionScores scores = predictCapture("scannet-scene0000", "scene0000_01.labels.ply", forest);
    std::printf("scene0000_01: forest %.3f, after mean-field %.3f (class-average %.3f -> %.3f)\n", scores.forest.overallAccuracy,
                scores.final.overallAccuracy, scores.forest.classAverageAccuracy, scores.final.classAverageAccuracy);
    // Measured 0.651 (forest) and 0.707 (after mean-field) with train's 128 splits an epoch and
    // context blocks of 16, 48 and 80 cm (0.587 and 0.649 with the paper's 4 splits),
    // docs/learning.md. Deterministic for the seed and thread count.
    EXPECT_GE(scores.forest.overallAccuracy, 0.60);
    EXPECT_GE(scores.final.overallAccuracy, 0.68);
    EXPECT_GT(scores.final.overallAccuracy, scores.forest.overallAccuracy);
}
