#include "../label/LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/Training.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// The two-colour plane with every band voxel labelled by its half (1: x < 0, 2: x >= 0).
Scene labelledPlane()
{
    Scene scene = twoColourPlane();
    scene.label = scene.createLabelGrid("label");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) scene.label->tree().setValue(it.getCoord(), it.getCoord().x() < 0 ? 1 : 2);
    return scene;
}

StreamingForest planeForest(const Scene& scene, TrainingReport* report = nullptr)
{
    TrainingParams params;
    params.features = VopParams{}; // the features these tests predict with
    params.forest.trees = 4;
    params.perClass = 300;
    params.epochs = 10;
    return trainForest({&scene}, {estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1))}, params, report);
}

} // namespace

TEST(ForestPrediction, ForestTrainedOnPaintedColoursLabelsTheBand)
{
    const Scene scene = labelledPlane();
    TrainingReport report;
    const StreamingForest forest = planeForest(scene, &report);
    EXPECT_EQ(report.classes, 2);
    EXPECT_EQ(report.samples, size_t(10 * 2 * 300));
    EXPECT_GT(forest.nodeCount(), 1u);

    const VoxelOrientedPatch vop(scene, estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1)));
    ForestPredictionStats stats;
    const auto predictions = predictBand(scene, vop, forest, &stats);
    EXPECT_EQ(stats.voxels, scene.sdf->activeVoxelCount()); // every voxel of the plane is in the band
    const auto labels = predictionLabels(*predictions, scene);
    EXPECT_EQ(labels->getName(), "forest_label");
    size_t right = 0, total = 0;
    for (auto it = labels->cbeginValueOn(); it; ++it, ++total) right += *it == scene.label->tree().getValue(it.getCoord());
    EXPECT_GT(double(right) / total, 0.95) << right << " of " << total;
}

TEST(ForestPrediction, UserLabelledVoxelsArePredictedButNotBlendedIntoQ)
{
    Scene scene = labelledPlane();
    const StreamingForest forest = planeForest(scene);
    scene.userLabel = scene.createLabelGrid("user_label");
    scene.userLabel->tree().setValue(openvdb::Coord(5, 5, 0), 1);
    const VoxelOrientedPatch vop(scene, estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1)));
    const auto predictions = predictBand(scene, vop, forest);
    EXPECT_TRUE(predictions->tree().isValueOn(openvdb::Coord(5, 5, 0))); // forest_label covers every band voxel
    EXPECT_TRUE(predictions->tree().isValueOn(openvdb::Coord(6, 5, 0)));
    scene.labelQ.reset();
    blendPredictions(scene, *predictions, 0.5f);
    EXPECT_FALSE(scene.labelQ->tree().isValueOn(openvdb::Coord(5, 5, 0))); // the stroke keeps its own label
    EXPECT_TRUE(scene.labelQ->tree().isValueOn(openvdb::Coord(6, 5, 0)));
}

TEST(ForestPrediction, TemperedPriorRaisesTheSharesToThePower)
{
    const std::vector<float> shares{0.0f, 0.64f, 0.36f};
    const std::vector<float> none = temperedPrior(shares, 0.0f);
    EXPECT_EQ(none, std::vector<float>(3, 1.0f)); // power 0: no prior at all
    EXPECT_EQ(temperedPrior(shares, 1.0f), shares);
    const std::vector<float> half = temperedPrior(shares, 0.5f);
    EXPECT_FLOAT_EQ(half[0], 0.0f); // a class the labels never showed stays impossible
    EXPECT_FLOAT_EQ(half[1], 0.8f);
    EXPECT_FLOAT_EQ(half[2], 0.6f);
    EXPECT_THROW(temperedPrior(shares, -0.5f), InputError);
    EXPECT_THROW(temperedPrior(shares, std::nanf("")), InputError);
}

TEST(ForestPrediction, ThePriorShiftsPredictionsTowardCommonClasses)
{
    const Scene scene = labelledPlane();
    const StreamingForest forest = planeForest(scene);
    const VoxelOrientedPatch vop(scene, estimateSceneFrame(scene, Eigen::Vector3f(0, 0, 1)));
    const auto countOf = [&](const std::vector<float>& prior, int label) {
        const auto labels = predictionLabels(*predictBand(scene, vop, forest, nullptr, prior), scene);
        size_t n = 0;
        for (auto it = labels->cbeginValueOn(); it; ++it) n += *it == label;
        return n;
    };
    // The plane's leaves are nearly pure (P_F of the other class about 1e-4), so a prior of a
    // million to one turns nearly every voxel to class 1, and its square root (a thousand to one)
    // only the uncertain ones along the colour edge.
    const std::vector<float> shares{0.0f, 1.0f - 1e-6f, 1e-6f};
    const size_t none = countOf({}, 1), tempered = countOf(temperedPrior(shares, 0.5f), 1), full = countOf(shares, 1);
    EXPECT_LE(none, tempered);
    EXPECT_LT(tempered, full);
    EXPECT_GT(full, scene.sdf->activeVoxelCount() * 9 / 10) << none << " " << tempered;
}

TEST(ForestPrediction, UnariesAreNegativeLogProbabilities)
{
    auto predictions = openvdb::Int64Grid::create(0);
    ClassDistribution d;
    d.classes = {2, 1, 0, 0};
    d.quanta = {204, 51, 0, 0}; // 0.8, 0.2
    predictions->tree().setValue(openvdb::Coord(1, 2, 3), d.pack());
    const ForestUnaries unaries(predictions, 4, 2.0f);
    std::array<UnaryCosts, 512> costs{};
    LeafMask covered;
    unaries.leafUnaries(openvdb::Coord(0, 0, 0), costs.data(), covered);
    const openvdb::Index n = openvdb::Int64Tree::LeafNodeType::coordToOffset(openvdb::Coord(1, 2, 3));
    EXPECT_EQ(covered.countOn(), 1u);
    ASSERT_TRUE(covered.isOn(n));
    ASSERT_EQ(costs[n].count, 2);
    EXPECT_EQ(costs[n].classes[0], 2);
    EXPECT_NEAR(costs[n].costs[0], -2.0f * std::log(0.8f), 1e-4);
    EXPECT_NEAR(costs[n].costs[1], -2.0f * std::log(0.2f), 1e-4);
    EXPECT_NEAR(costs[n].otherCost, -2.0f * std::log(1.0f / 510.0f), 1e-3); // nothing left for the others: the floor
}

TEST(ForestPrediction, BlendMixesQAndThePredictionsWithGamma)
{
    Scene scene = twoColourPlane();
    scene.labelQ = openvdb::Int64Grid::create(0);
    const openvdb::Coord a(1, 1, 0), b(2, 1, 0);
    scene.labelQ->tree().setValue(a, ClassDistribution::certain(1));
    auto predictions = openvdb::Int64Grid::create(0);
    predictions->tree().setValue(a, ClassDistribution::certain(2));
    predictions->tree().setValue(b, ClassDistribution::certain(3));
    blendPredictions(scene, *predictions, 0.75f);
    const ClassDistribution q = ClassDistribution::unpack(scene.labelQ->tree().getValue(a));
    EXPECT_EQ(q.classes[0], 1);
    EXPECT_NEAR(q.probability(0), 0.75f, 0.01f);
    EXPECT_EQ(q.classes[1], 2);
    EXPECT_NEAR(q.probability(1), 0.25f, 0.01f);
    EXPECT_EQ(ClassDistribution::unpack(scene.labelQ->tree().getValue(b)).top(), 3); // no Q yet: takes P_F
    EXPECT_THROW(blendPredictions(scene, *predictions, 1.5f), InputError);
}
