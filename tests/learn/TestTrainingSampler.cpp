#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/TrainingSampler.h"

#include <gtest/gtest.h>

#include <set>

using namespace vdbpaint;

namespace {

/// Class 1 on 5000 voxels, class 2 on 300, class 3 on 20.
openvdb::Int32Grid::Ptr unequalLabels()
{
    auto grid = openvdb::Int32Grid::create(0);
    auto acc = grid->getAccessor();
    int i = 0;
    for (const auto& [label, count] : {std::pair{1, 5000}, std::pair{2, 300}, std::pair{3, 20}})
        for (int k = 0; k < count; ++k, ++i) acc.setValue(openvdb::Coord(i % 97, i / 97, 0), label);
    acc.setValue(openvdb::Coord(0, 0, 5), 0); // active but unlabelled: never drawn
    return grid;
}

} // namespace

TEST(TrainingSampler, DrawsEqualNumbersPerClassWithoutRepeats)
{
    TrainingSampler sampler(*unequalLabels(), {200, 7});
    EXPECT_EQ(sampler.classCount(), 3);
    const LabelledVoxels draw = sampler.draw();
    std::array<int, 4> perClass{};
    std::set<openvdb::Coord> distinct;
    for (size_t i = 0; i < draw.size(); ++i) {
        ++perClass[draw.labels[i]];
        distinct.insert(draw.voxels[i]);
    }
    EXPECT_EQ(perClass[0], 0);
    EXPECT_EQ(perClass[1], 200);
    EXPECT_EQ(perClass[2], 200);
    EXPECT_EQ(perClass[3], 20); // all it has
    EXPECT_EQ(distinct.size(), draw.size());
}

TEST(TrainingSampler, LabelsMatchTheGridAndDrawsAreSeeded)
{
    const auto labels = unequalLabels();
    TrainingSampler a(*labels, {100, 3}), b(*labels, {100, 3}), c(*labels, {100, 4});
    const LabelledVoxels first = a.draw(), same = b.draw(), other = c.draw(), second = a.draw();
    for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(labels->tree().getValue(first.voxels[i]), first.labels[i]);
    EXPECT_EQ(first.voxels, same.voxels);
    EXPECT_NE(first.voxels, other.voxels);
    EXPECT_NE(first.voxels, second.voxels); // successive draws are fresh samples
}

TEST(TrainingSampler, RejectsLabelsBeyondTheClassIds)
{
    auto labels = unequalLabels();
    labels->tree().setValue(openvdb::Coord(3, 3, 3), 300);
    EXPECT_THROW(TrainingSampler(*labels, {10, 1}), InputError);
}
