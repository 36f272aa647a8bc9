#include "vdbpaint/eval/LabelEvaluation.h"

#include <gtest/gtest.h>

#include <random>

using namespace vdbpaint;
using openvdb::Coord;

namespace {

openvdb::Int32Grid::Ptr grid() { return openvdb::Int32Grid::create(0); }

const ClassScore* find(const LabelScores& s, int id)
{
    for (const ClassScore& c : s.classes)
        if (c.id == id) return &c;
    return nullptr;
}

} // namespace

TEST(LabelEvaluation, HandMadeGridsGiveKnownScores)
{
    const auto gt = grid(), pred = grid();
    auto g = gt->getAccessor(), p = pred->getAccessor();
    // Class 1: five voxels, the last in a leaf where the prediction has no leaf at all.
    g.setValueOn(Coord(0, 0, 0), 1); p.setValueOn(Coord(0, 0, 0), 1);
    g.setValueOn(Coord(1, 0, 0), 1); p.setValueOn(Coord(1, 0, 0), 1);
    g.setValueOn(Coord(2, 0, 0), 1); p.setValueOn(Coord(2, 0, 0), 2);
    g.setValueOn(Coord(3, 0, 0), 1); p.setValueOff(Coord(3, 0, 0), 1); // inactive = no prediction
    g.setValueOn(Coord(100, 0, 0), 1);
    // Class 2: three voxels.
    g.setValueOn(Coord(0, 1, 0), 2); p.setValueOn(Coord(0, 1, 0), 2);
    g.setValueOn(Coord(1, 1, 0), 2); p.setValueOn(Coord(1, 1, 0), 2);
    g.setValueOn(Coord(2, 1, 0), 2); p.setValueOn(Coord(2, 1, 0), 1);
    // Class 3: two voxels, one predicted 0.
    g.setValueOn(Coord(0, 2, 0), 3); p.setValueOn(Coord(0, 2, 0), 0);
    g.setValueOn(Coord(1, 2, 0), 3); p.setValueOn(Coord(1, 2, 0), 3);
    // Not evaluated: ground truth 0, an inactive ground truth, predictions where there is none.
    g.setValueOn(Coord(0, 3, 0), 0); p.setValueOn(Coord(0, 3, 0), 1);
    g.setValueOff(Coord(1, 3, 0), 2); p.setValueOn(Coord(1, 3, 0), 1);
    p.setValueOn(Coord(50, 50, 50), 3);

    const LabelScores s = evaluateLabels(*pred, *gt);
    EXPECT_EQ(s.evaluated, 10u);
    EXPECT_EQ(s.covered, 7u);
    EXPECT_EQ(s.correct, 5u);
    EXPECT_DOUBLE_EQ(s.overallAccuracy, 0.5);
    EXPECT_DOUBLE_EQ(s.coverage, 0.7);
    ASSERT_EQ(s.classes.size(), 3u);
    EXPECT_EQ(s.classes[0].id, 1);
    EXPECT_EQ(s.classes[2].id, 3);
    const ClassScore* c1 = find(s, 1);
    EXPECT_EQ(c1->gtVoxels, 5u);
    EXPECT_EQ(c1->predicted, 3u);
    EXPECT_EQ(c1->correct, 2u);
    EXPECT_DOUBLE_EQ(c1->accuracy, 0.4);
    EXPECT_DOUBLE_EQ(c1->iou, 2.0 / 6.0);
    const ClassScore* c2 = find(s, 2);
    EXPECT_EQ(c2->predicted, 3u);
    EXPECT_DOUBLE_EQ(c2->accuracy, 2.0 / 3.0);
    EXPECT_DOUBLE_EQ(c2->iou, 0.5);
    const ClassScore* c3 = find(s, 3);
    EXPECT_EQ(c3->predicted, 1u);
    EXPECT_DOUBLE_EQ(c3->accuracy, 0.5);
    EXPECT_DOUBLE_EQ(c3->iou, 0.5);
    EXPECT_DOUBLE_EQ(s.classAverageAccuracy, (0.4 + 2.0 / 3.0 + 0.5) / 3.0);
    EXPECT_DOUBLE_EQ(s.meanIoU, (2.0 / 6.0 + 0.5 + 0.5) / 3.0);
}

TEST(LabelEvaluation, PerfectEmptyAndTiledGrids)
{
    const auto gt = grid();
    gt->tree().setValueOn(Coord(5, 5, 5), 4);
    gt->tree().setValueOn(Coord(-20, 3, 9), 300); // ids beyond the class table's range count too
    gt->tree().addTile(1, Coord(64, 0, 0), 2, true); // an active tile of 8^3 voxels
    const LabelScores same = evaluateLabels(*gt, *gt);
    EXPECT_EQ(same.evaluated, 514u);
    EXPECT_DOUBLE_EQ(same.overallAccuracy, 1.0);
    EXPECT_DOUBLE_EQ(same.classAverageAccuracy, 1.0);
    EXPECT_DOUBLE_EQ(same.meanIoU, 1.0);
    EXPECT_DOUBLE_EQ(same.coverage, 1.0);
    ASSERT_EQ(same.classes.size(), 3u);
    EXPECT_EQ(same.classes[2].id, 300);
    EXPECT_EQ(same.classes[0].gtVoxels, 512u);

    const LabelScores none = evaluateLabels(*grid(), *gt);
    EXPECT_EQ(none.evaluated, 514u);
    EXPECT_EQ(none.covered, 0u);
    EXPECT_DOUBLE_EQ(none.overallAccuracy, 0.0);
    EXPECT_DOUBLE_EQ(none.meanIoU, 0.0);

    const LabelScores empty = evaluateLabels(*gt, *grid());
    EXPECT_EQ(empty.evaluated, 0u);
    EXPECT_TRUE(empty.classes.empty());
    EXPECT_DOUBLE_EQ(empty.overallAccuracy, 0.0);
}

TEST(LabelEvaluation, ParallelCountsMatchAVoxelByVoxelCount)
{
    const auto gt = grid(), pred = grid();
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> coord(-200, 200), label(0, 5);
    for (int n = 0; n < 50000; ++n) {
        const Coord c(coord(rng), coord(rng), coord(rng) / 20);
        gt->tree().setValueOn(c, label(rng));
        if (rng() % 4) pred->tree().setValueOn(c, label(rng));
    }
    size_t evaluated = 0, covered = 0, correct = 0;
    for (auto it = gt->cbeginValueOn(); it; ++it) {
        if (*it == 0) continue;
        ++evaluated;
        int32_t v = 0;
        if (!pred->tree().probeValue(it.getCoord(), v)) v = 0;
        covered += v != 0;
        correct += v == *it;
    }
    const LabelScores s = evaluateLabels(*pred, *gt);
    EXPECT_EQ(s.evaluated, evaluated);
    EXPECT_EQ(s.covered, covered);
    EXPECT_EQ(s.correct, correct);
    EXPECT_EQ(s.classes.size(), 5u);
}
