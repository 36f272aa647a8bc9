#include "vdbpaint/scene/LabelSource.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace vdbpaint {

namespace {

using Int32Leaf = openvdb::Int32Tree::LeafNodeType;

/// The active values of one grid over one leaf's voxels: from its leaf, or from the tile (or
/// background) covering the leaf when it has none; inactive voxels read 0. Null grid: all 0.
class LeafValues {
public:
    LeafValues(const openvdb::Int32Grid* grid, const openvdb::Coord& origin)
    {
        if (!grid) return;
        mLeaf = grid->tree().probeConstLeaf(origin);
        if (!mLeaf && grid->tree().isValueOn(origin)) mTile = grid->tree().getValue(origin);
    }
    int32_t operator[](openvdb::Index n) const
    {
        if (!mLeaf) return mTile;
        return mLeaf->isValueOn(n) ? mLeaf->getValue(n) : 0;
    }

private:
    const Int32Leaf* mLeaf = nullptr;
    int32_t mTile = 0;
};

/// scene.label's active voxels, each set by the rule (see the header) from the grids given.
openvdb::Int32Grid::Ptr deriveSources(const Scene& scene, const openvdb::Int32Grid* before, const openvdb::Int32Grid* previous,
                                      LabelSource origin)
{
    openvdb::Int32Grid::Ptr out = scene.label->deepCopy();
    out->setName("label_source");
    out->setTransform(scene.transform());
    out->tree().voxelizeActiveTiles();
    const openvdb::Int32Grid* user = scene.userLabel.get();
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(out->tree());
    leaves.foreach([&](Int32Leaf& leaf, size_t) {
        const LeafValues userValues(user, leaf.origin()), beforeValues(before, leaf.origin()), previousValues(previous, leaf.origin());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Index n = it.pos();
            const auto was = static_cast<LabelSource>(previousValues[n]);
            it.setValue(static_cast<int32_t>(labelSourceOf(*it, userValues[n], beforeValues[n], was, origin)));
        }
    });
    return out;
}

void addCounts(LabelSourceCounts& to, int32_t value, uint64_t voxels)
{
    if (value >= 0 && value < kLabelSourceCount) to.voxels[size_t(value)] += voxels;
    else to.invalid += voxels;
}

} // namespace

const char* labelSourceName(LabelSource source)
{
    switch (source) {
    case LabelSource::None: return "none";
    case LabelSource::Painted: return "painted";
    case LabelSource::Propagated: return "propagated";
    case LabelSource::Forest: return "forest";
    }
    return "?";
}

std::array<uint8_t, 3> labelSourceColour(LabelSource source)
{
    switch (source) {
    case LabelSource::Painted: return {255, 190, 0};
    case LabelSource::Propagated: return {60, 150, 255};
    case LabelSource::Forest: return {70, 200, 90};
    case LabelSource::None: break;
    }
    return {110, 110, 110};
}

LabelSource labelSourceOf(int32_t label, int32_t user, int32_t before, LabelSource previous, LabelSource origin)
{
    if (label == 0) return LabelSource::None;
    if (user == label) return LabelSource::Painted;
    const bool inherited = previous == LabelSource::Propagated || previous == LabelSource::Forest;
    return before == label && inherited ? previous : origin;
}

LabelSource legacyOrigin(const Scene& scene) { return scene.forestLabel ? LabelSource::Forest : LabelSource::Propagated; }

void ensureLabelSource(Scene& scene)
{
    if (scene.label && !scene.labelSource) scene.labelSource = deriveSources(scene, nullptr, nullptr, legacyOrigin(scene));
}

LabelSourceTracker::LabelSourceTracker(const Scene& scene)
{
    if (!scene.label) return;
    mLabel = scene.label->deepCopy();
    mSource = scene.labelSource ? scene.labelSource->deepCopy() : deriveSources(scene, nullptr, nullptr, legacyOrigin(scene));
}

void LabelSourceTracker::update(Scene& scene, LabelSource origin)
{
    if (!scene.label) {
        scene.labelSource = nullptr;
        mLabel = mSource = nullptr;
        return;
    }
    scene.labelSource = deriveSources(scene, mLabel.get(), mSource.get(), origin);
    mLabel = scene.label->deepCopy();
    mSource = scene.labelSource->deepCopy();
}

LabelSourceCounts countLabelSources(const openvdb::Int32Grid& grid)
{
    openvdb::tree::LeafManager<const openvdb::Int32Tree> leaves(grid.tree());
    LabelSourceCounts counts = tbb::parallel_reduce(
        leaves.leafRange(), LabelSourceCounts{},
        [](const openvdb::tree::LeafManager<const openvdb::Int32Tree>::LeafRange& range, LabelSourceCounts c) {
            for (auto leaf = range.begin(); leaf; ++leaf)
                for (auto it = leaf->cbeginValueOn(); it; ++it) addCounts(c, *it, 1);
            return c;
        },
        [](LabelSourceCounts a, const LabelSourceCounts& b) {
            for (int s = 0; s < kLabelSourceCount; ++s) a.voxels[size_t(s)] += b.voxels[size_t(s)];
            a.invalid += b.invalid;
            return a;
        });
    // Active tiles (a grid from another tool): each counts all its voxels.
    openvdb::Int32Tree::ValueOnCIter tiles = grid.tree().cbeginValueOn();
    tiles.setMaxDepth(openvdb::Int32Tree::ValueOnCIter::LEAF_DEPTH - 1);
    for (; tiles; ++tiles)
        if (!tiles.isVoxelValue()) addCounts(counts, *tiles, tiles.getVoxelCount());
    return counts;
}

std::string describeLabelSources(const LabelSourceCounts& counts)
{
    std::string text = fmt::format("painted {}, propagated {}, forest {}, none {}", counts.of(LabelSource::Painted),
                                   counts.of(LabelSource::Propagated), counts.of(LabelSource::Forest), counts.of(LabelSource::None));
    if (counts.invalid) text += fmt::format(", {} invalid", counts.invalid);
    return text;
}

} // namespace vdbpaint
