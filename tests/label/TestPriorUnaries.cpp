// Tests for label/PriorUnaries.h: the geodesic prior is added to another source's unaries, voxel
// by voxel, and alone where that source covers nothing.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/PriorUnaries.h"

#include <gtest/gtest.h>

using namespace vdbpaint;

namespace {

/// Covers the voxels of the leaf at the origin with x < 4: class 1 costs 0.5, class 2 costs 1,
/// unlisted classes 3.
class HalfLeafSource : public UnarySource {
public:
    void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const override
    {
        if (origin != openvdb::Coord(0)) return;
        for (openvdb::Index n = 0; n < LeafMask::SIZE; ++n) {
            if (openvdb::Int32Tree::LeafNodeType::offsetToLocalCoord(n).x() >= 4) continue;
            UnaryCosts& u = costs[n];
            u.count = 2;
            u.classes = {1, 2, 0, 0};
            u.costs = {0.5f, 1.0f, 0.0f, 0.0f};
            u.otherCost = 3.0f;
            covered.setOn(n);
        }
    }
};

/// The cost @a u gives class @a id.
float costOf(const UnaryCosts& u, int id)
{
    for (int s = 0; s < u.count; ++s)
        if (u.classes[s] == id) return u.costs[s];
    return u.otherCost;
}

struct LeafUnaries {
    std::array<UnaryCosts, LeafMask::SIZE> costs{};
    LeafMask covered;
};

LeafUnaries unariesAtOrigin(const UnarySource& source)
{
    LeafUnaries leaf;
    source.leafUnaries(openvdb::Coord(0), leaf.costs.data(), leaf.covered);
    return leaf;
}

} // namespace

TEST(PriorUnaries, ThePriorsCostIsAddedToEveryOtherClassAndAloneWhereTheBaseCoversNothing)
{
    auto labels = openvdb::Int32Grid::create(0);
    labels->tree().setValueOn(openvdb::Coord(1, 0, 0), 2); // base lists 2
    labels->tree().setValueOn(openvdb::Coord(2, 0, 0), 5); // base does not list 5
    labels->tree().setValueOn(openvdb::Coord(6, 0, 0), 1); // base covers nothing there
    const LeafUnaries leaf = unariesAtOrigin(*withGeodesicPrior(std::make_shared<HalfLeafSource>(), labels, 2.0f));
    const auto at = [&](int x) -> const UnaryCosts& { return leaf.costs[openvdb::Int32Tree::LeafNodeType::coordToOffset(openvdb::Coord(x, 0, 0))]; };

    EXPECT_FLOAT_EQ(costOf(at(0), 1), 0.5f); // no prior: the base as it is
    EXPECT_FLOAT_EQ(costOf(at(0), 7), 3.0f);
    EXPECT_FLOAT_EQ(costOf(at(1), 2), 1.0f);
    EXPECT_FLOAT_EQ(costOf(at(1), 1), 2.5f);
    EXPECT_FLOAT_EQ(costOf(at(1), 7), 5.0f);
    EXPECT_FLOAT_EQ(costOf(at(2), 5), 3.0f); // listed now, at the base's unlisted cost
    EXPECT_FLOAT_EQ(costOf(at(2), 1), 2.5f);
    EXPECT_FLOAT_EQ(costOf(at(2), 7), 5.0f);
    EXPECT_TRUE(leaf.covered.isOn(openvdb::Int32Tree::LeafNodeType::coordToOffset(openvdb::Coord(6, 0, 0))));
    EXPECT_FLOAT_EQ(costOf(at(6), 1), 0.0f);
    EXPECT_FLOAT_EQ(costOf(at(6), 2), 2.0f);
    EXPECT_FALSE(leaf.covered.isOn(openvdb::Int32Tree::LeafNodeType::coordToOffset(openvdb::Coord(7, 0, 0))));
}

TEST(PriorUnaries, APriorClassTakesTheCostliestSlotWhenTheBaseListsFour)
{
    class FourClasses : public UnarySource {
    public:
        void leafUnaries(const openvdb::Coord&, UnaryCosts* costs, LeafMask& covered) const override
        {
            costs[0].count = 4;
            costs[0].classes = {1, 2, 3, 4};
            costs[0].costs = {0.1f, 0.9f, 0.3f, 0.4f};
            costs[0].otherCost = 2.0f;
            covered.setOn(0);
        }
    };
    auto labels = openvdb::Int32Grid::create(0);
    labels->tree().setValueOn(openvdb::Coord(0), 9);
    const LeafUnaries leaf = unariesAtOrigin(*withGeodesicPrior(std::make_shared<FourClasses>(), labels, 1.0f));
    const UnaryCosts& u = leaf.costs[0];
    ASSERT_EQ(u.count, 4);
    EXPECT_FLOAT_EQ(costOf(u, 9), 2.0f);
    EXPECT_FLOAT_EQ(costOf(u, 1), 1.1f);
    EXPECT_FLOAT_EQ(costOf(u, 2), 3.0f); // dropped from the list: the unlisted cost
    EXPECT_FLOAT_EQ(u.otherCost, 3.0f);
}

TEST(PriorUnaries, BadArgumentsAreRefused)
{
    auto labels = openvdb::Int32Grid::create(0);
    EXPECT_THROW(withGeodesicPrior(nullptr, labels, 1.0f), InputError);
    EXPECT_THROW(withGeodesicPrior(std::make_shared<HalfLeafSource>(), nullptr, 1.0f), InputError);
    EXPECT_THROW(withGeodesicPrior(std::make_shared<HalfLeafSource>(), labels, -1.0f), InputError);
    EXPECT_THROW(withGeodesicPrior(std::make_shared<HalfLeafSource>(), labels, std::numeric_limits<float>::quiet_NaN()), InputError);
}
