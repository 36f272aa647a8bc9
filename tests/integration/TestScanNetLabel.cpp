// The labelling figures of the paint-and-propagate issue, on ScanNet scene0000_00 imported at 2 cm
// with simulated 5 cm dabs on every ground-truth instance (docs/labelling.md).
#include "../TestData.h"

#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/eval/SimulatedUser.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/scene/ScanImport.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const char* kScan = "scannet-scene0000/scene0000_00.labels.ply";

Scene importScanNet()
{
    Scene scene = importScan(readPly(sharedData() / kScan), ImportParams{});
    scene.classes = ClassTable::read(sharedData() / "scannet-scene0000" / "nyu40-classes.txt");
    return scene;
}

/// Paints one dab per @a pointsPerDab ground-truth voxels of every instance and propagates, with
/// the geodesic prior at @a thetaGeodesic (2: what `label` uses; 0: off).
LabelScores labelWithDabs(Scene& scene, int pointsPerDab, MeanFieldMethod method, double thetaGeodesic, size_t* painted = nullptr)
{
    SimulatedUserParams user;
    user.pointsPerDab = pointsPerDab;
    user.radius = 0.05;
    user.seed = 1;
    MeanFieldParams params;
    params.method = method;
    params.thetaGeodesic = thetaGeodesic;
    MeanFieldSolver solver(scene, params);
    for (const Stroke& s : simulateDabs(scene, user)) applyStroke(scene, solver, s);
    if (painted) *painted = scene.userLabel->activeVoxelCount();
    const ConvergenceStats stats = solveToConvergence(solver, 300);
    EXPECT_TRUE(stats.converged) << stats.iterations << " iterations";
    solver.writeLabels();
    return evaluateLabels(*scene.label, *scene.gtLabel);
}

} // namespace

TEST(ScanNetLabel, DabsOnEveryInstancePropagateToTheObjects)
{
    VDBPAINT_REQUIRE_DATA(kScan);
    // Measured with seed 1 (docs/performance.md, Labelling): mean-field alone 0.796 (a dab per
    // 200 points); with the geodesic prior 0.845 and 0.884 (a dab per 100).
    struct Case {
        int pointsPerDab;
        double thetaGeodesic, required;
    };
    double withoutPrior = 0.0;
    for (const Case& c : {Case{200, 0.0, 0.78}, Case{200, 2.0, 0.83}, Case{100, 2.0, 0.87}}) {
        Scene scene = importScanNet();
        size_t painted = 0;
        const LabelScores scores = labelWithDabs(scene, c.pointsPerDab, MeanFieldMethod::Fast, c.thetaGeodesic, &painted);
        std::printf("one dab per %d points, geodesic prior %.1f: overall %.3f, class-average %.3f, mean IoU %.3f, %zu user-labelled voxels\n",
                    c.pointsPerDab, c.thetaGeodesic, scores.overallAccuracy, scores.classAverageAccuracy, scores.meanIoU, painted);
        EXPECT_GE(scores.overallAccuracy, c.required) << "one dab per " << c.pointsPerDab << " points, prior " << c.thetaGeodesic;
        EXPECT_DOUBLE_EQ(scores.coverage, 1.0);
        if (c.thetaGeodesic == 0.0) {
            withoutPrior = scores.overallAccuracy;
        } else if (c.pointsPerDab == 200) {
            EXPECT_GE(scores.overallAccuracy, withoutPrior + 0.03) << "the prior must help";
        }
    }
}

TEST(ScanNetLabel, FastSolverAgreesWithTheReference)
{
    VDBPAINT_REQUIRE_DATA(kScan);
    Scene reference = importScanNet(), fast = importScanNet();
    labelWithDabs(reference, 200, MeanFieldMethod::Reference, 0.0);
    labelWithDabs(fast, 200, MeanFieldMethod::Fast, 0.0);
    // Over every band voxel, and over the surface voxels the scan's points fall in.
    const LabelScores band = evaluateLabels(*fast.label, *reference.label);
    size_t agree = 0, total = 0;
    for (auto it = reference.gtLabel->cbeginValueOn(); it; ++it, ++total)
        agree += fast.label->tree().getValue(it.getCoord()) == reference.label->tree().getValue(it.getCoord());
    std::printf("fast vs reference: %.4f of band voxels, %.4f of point voxels agree\n", band.overallAccuracy, double(agree) / total);
    // The issue asks for >= 0.98; measured 0.987 of band voxels with the default 40 isotropic
    // offsets (docs/performance.md, Labelling).
    EXPECT_GE(band.overallAccuracy, 0.98);
    EXPECT_GE(double(agree) / total, 0.98);
}
