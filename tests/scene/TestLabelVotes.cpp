#include "vdbpaint/scene/LabelVotes.h"

#include <gtest/gtest.h>

using namespace vdbpaint;

TEST(LabelVotes, EachVoxelKeepsItsMostVotedIdAndTiesGoToTheSmallest)
{
    openvdb::initialize();
    const openvdb::Coord a(0, 0, 0), b(1, 0, 0), c(-5, 7, 2);
    std::vector<LabelVote> votes = {{a, 2}, {b, 5}, {a, 1}, {c, 4}, {a, 2}, {b, 3}};
    const auto grid = majorityVoteGrid(votes, openvdb::math::Transform::createLinearTransform(0.02), "gt_label");
    EXPECT_EQ(grid->getName(), "gt_label");
    EXPECT_DOUBLE_EQ(grid->voxelSize()[0], 0.02);
    EXPECT_EQ(grid->activeVoxelCount(), 3u);
    const auto acc = grid->getConstAccessor();
    EXPECT_EQ(acc.getValue(a), 2);
    EXPECT_EQ(acc.getValue(b), 3);
    EXPECT_EQ(acc.getValue(c), 4);
    EXPECT_FALSE(acc.isValueOn(openvdb::Coord(0, 1, 0)));
}

TEST(LabelVotes, NoVotesGiveAnEmptyGrid)
{
    openvdb::initialize();
    std::vector<LabelVote> votes;
    EXPECT_EQ(majorityVoteGrid(votes, openvdb::math::Transform::createLinearTransform(0.01), "x")->activeVoxelCount(), 0u);
}
