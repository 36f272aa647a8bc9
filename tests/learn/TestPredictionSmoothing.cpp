// Tests for learn/PredictionSmoothing.h: predict smooths an unpainted scene as before (15 cm, the
// forest at weight 0.3) and a painted one as label does, with the strokes' geodesic prior added
// to the forest's unaries.
#include "../label/LabelFixtures.h"

#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/PredictionSmoothing.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// The forest's view of the plane: class 2 (blue) at 0.6 and class 1 (red) at 0.4 everywhere.
openvdb::Int64Grid::Ptr bluishPredictions(const Scene& scene)
{
    ClassDistribution d;
    d.classes = {2, 1, 0, 0};
    d.quanta = {153, 102, 0, 0};
    auto grid = openvdb::Int64Grid::create(0);
    grid->setTransform(scene.transform());
    grid->tree().topologyUnion(scene.sdf->tree());
    for (auto it = grid->tree().beginValueOn(); it; ++it) it.setValue(d.pack());
    return grid;
}

/// The cost the unaries give class @a id at surface voxel (x, y, 0).
float unaryCost(const UnarySource& source, int x, int y, int id)
{
    const openvdb::Coord ijk(x, y, 0);
    std::array<UnaryCosts, LeafMask::SIZE> costs{};
    LeafMask covered;
    source.leafUnaries(ijk & ~openvdb::Int32(7), costs.data(), covered); // the leaf's origin
    const UnaryCosts& u = costs[openvdb::Int64Tree::LeafNodeType::coordToOffset(ijk)];
    EXPECT_TRUE(covered.isOn(openvdb::Int64Tree::LeafNodeType::coordToOffset(ijk)));
    for (int s = 0; s < u.count; ++s)
        if (u.classes[s] == id) return u.costs[s];
    return u.otherCost;
}

} // namespace

TEST(PredictionSmoothing, AnUnpaintedSceneKeepsTheWideSmoothingAndAPaintedOneLabelsSettings)
{
    Scene scene = twoColourPlane();
    EXPECT_FALSE(hasUserLabels(scene));
    EXPECT_DOUBLE_EQ(predictionDefaults(scene).radius, predictionSmoothingParams().radius);
    EXPECT_FLOAT_EQ(predictionDefaults(scene).unaryWeight, kPredictionUnaryWeight);
    paintUserLabels(scene, 1, 0.03, {Eigen::Vector3d(-0.2, 0.0, 0.0)});
    EXPECT_TRUE(hasUserLabels(scene));
    EXPECT_DOUBLE_EQ(predictionDefaults(scene).radius, MeanFieldParams{}.radius);
    EXPECT_FLOAT_EQ(predictionDefaults(scene).unaryWeight, 1.0f);
}

TEST(PredictionSmoothing, TheStrokesPriorOutweighsAnUnsureForestOnAPaintedScene)
{
    Scene scene = twoColourPlane();
    const auto predictions = bluishPredictions(scene);
    // Unpainted: the forest's view alone, blue cheaper than red everywhere.
    const auto alone = predictionUnaries(scene, predictions, 1.0f, 2.0, GeodesicParams{});
    EXPECT_LT(unaryCost(*alone, -20, 0, 2), unaryCost(*alone, -20, 0, 1));
    // A stroke on each half: their prior makes red the cheaper class on the whole red half.
    paintUserLabels(scene, 1, 0.03, {Eigen::Vector3d(-0.2, 0.0, 0.0)});
    paintUserLabels(scene, 2, 0.03, {Eigen::Vector3d(0.2, 0.0, 0.0)});
    const auto painted = predictionUnaries(scene, predictions, 1.0f, 2.0, GeodesicParams{});
    EXPECT_LT(unaryCost(*painted, -20, 0, 1), unaryCost(*painted, -20, 0, 2));
    EXPECT_LT(unaryCost(*painted, -2, 25, 1), unaryCost(*painted, -2, 25, 2));
    EXPECT_LT(unaryCost(*painted, 2, 25, 2), unaryCost(*painted, 2, 25, 1));
    // No prior weight: the forest alone again.
    const auto off = predictionUnaries(scene, predictions, 1.0f, 0.0, GeodesicParams{});
    EXPECT_LT(unaryCost(*off, -20, 0, 2), unaryCost(*off, -20, 0, 1));
}
