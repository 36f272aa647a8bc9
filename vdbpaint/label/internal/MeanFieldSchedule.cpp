#include "vdbpaint/label/internal/MeanFieldSchedule.h"

#include "vdbpaint/scene/ClassDistribution.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <utility>

namespace vdbpaint::internal {

namespace {

/// Per-thread scratch of a sweep.
struct StepScratch : UpdateScratch {
    std::array<UnaryCosts, kLeafVoxels> unary{};
    std::vector<int64_t> paddedQ; ///< the swept leaf's padded block (PaddedQFill)
};

/// The scheduled leaves grouped into blocks, the blocks by colour (see the file comment).
struct SweepBlocks {
    /// (block coordinates, index into scheduled), sorted by colour, block and index.
    std::vector<std::pair<openvdb::Coord, size_t>> keyed;
    std::array<std::vector<std::pair<size_t, size_t>>, 8> colours; ///< per colour, its blocks: [begin, end) into keyed
};

inline int floorDiv(int v, int d) { return v >= 0 ? v / d : -((-v + d - 1) / d); }
inline int colourOf(const openvdb::Coord& block) { return (block.x() & 1) << 2 | (block.y() & 1) << 1 | (block.z() & 1); }

SweepBlocks sweepBlocks(const BandLeaf* leaves, const std::vector<int32_t>& scheduled, int reachLeaves)
{
    const int blockLeaves = std::max(4, reachLeaves);
    SweepBlocks blocks;
    blocks.keyed.reserve(scheduled.size());
    for (size_t s = 0; s < scheduled.size(); ++s) {
        const openvdb::Coord o = leaves[scheduled[s]].q->origin();
        blocks.keyed.emplace_back(openvdb::Coord(floorDiv(leafStep(o.x()), blockLeaves), floorDiv(leafStep(o.y()), blockLeaves),
                                                 floorDiv(leafStep(o.z()), blockLeaves)),
                                  s);
    }
    std::sort(blocks.keyed.begin(), blocks.keyed.end(), [](const auto& a, const auto& b) {
        const int ca = colourOf(a.first), cb = colourOf(b.first);
        if (ca != cb) return ca < cb;
        return a.first != b.first ? a.first < b.first : a.second < b.second;
    });
    for (size_t i = 0; i < blocks.keyed.size();) {
        size_t j = i + 1;
        while (j < blocks.keyed.size() && blocks.keyed[j].first == blocks.keyed[i].first) ++j;
        blocks.colours[size_t(colourOf(blocks.keyed[i].first))].emplace_back(i, j);
        i = j;
    }
    return blocks;
}

/// The largest change, in quanta, of any class's probability between two distributions.
int largestChange(const ClassDistribution& a, const ClassDistribution& b)
{
    const auto quantaOf = [](const ClassDistribution& d, uint8_t id) {
        for (int s = 0; s < ClassDistribution::kSlots && d.quanta[s]; ++s)
            if (d.classes[s] == id) return int(d.quanta[s]);
        return 0;
    };
    int largest = 0;
    for (int s = 0; s < ClassDistribution::kSlots; ++s) {
        if (a.quanta[s]) largest = std::max(largest, std::abs(a.quanta[s] - quantaOf(b, a.classes[s])));
        if (b.quanta[s]) largest = std::max(largest, std::abs(b.quanta[s] - quantaOf(a, b.classes[s])));
    }
    return largest;
}

/// Calls visit(n, k) for the band voxels of @a band in offset order, or its reverse @a backwards:
/// n the voxel's offset, k its rank among the @a bandCount band voxels (in offset order).
template<typename Visit>
inline void forEachBandVoxel(const LeafMask& band, int bandCount, bool backwards, Visit&& visit)
{
    int rank = backwards ? bandCount - 1 : 0;
    constexpr int kWords = int(LeafMask::WORD_COUNT);
    for (int w = 0; w < kWords; ++w) {
        const int word = backwards ? kWords - 1 - w : w;
        for (uint64_t bits = band.template getWord<uint64_t>(word); bits;) {
            const int bit = backwards ? 63 - __builtin_clzll(bits) : __builtin_ctzll(bits);
            bits ^= uint64_t(1) << bit;
            visit(word * 64 + bit, backwards ? rank-- : rank++);
        }
    }
}

/// Sweeps the band voxels of @a leaf, whose padded block is in scratch.paddedQ: user labels are
/// clamped, confident voxels of a leaf that is not dirty skipped, the others updated in place
/// (in Q and in the block, so the voxels after them see the new Q).
LeafOutcome sweepLeaf(const StepInputs& in, const BandLeaf& leaf, bool backwards, StepScratch& scratch)
{
    const openvdb::Coord origin = leaf.q->origin();
    LeafMask covered; // the sources in order where they cover the voxel, eq. (5) elsewhere
    for (const auto& source : *in.sources) source->leafUnaries(origin, scratch.unary.data(), covered);
    const LabelLeaf* user = in.userTree ? in.userTree->probeConstLeaf(origin) : nullptr;
    int64_t* const q = leaf.q->buffer().data();
    int64_t* const padded = scratch.paddedQ.data();
    LeafOutcome outcome;
    forEachBandVoxel(leaf.q->getValueMask(), leaf.bandCount, backwards, [&](int n, int k) {
        const int64_t old = q[n];
        int64_t result;
        if (user && user->isValueOn(n) && user->getValue(n) > 0) {
            result = ClassDistribution::certain(user->getValue(n)); // eq. (6): clamped
        } else if ((!leaf.dirty && ClassDistribution::unpack(old).quanta[0] >= in.quantumConfident) || leaf.edges.empty()) {
            return;
        } else {
            ++outcome.updated;
            const VoxelStencil stencil{padded + paddedIndex(n, in.padding), in.paddedOffsets,
                                       leaf.edges.data() + size_t(k) * size_t(in.stencilSize), in.stencilSize};
            const UnaryCosts& unary = covered.isOn(n) ? scratch.unary[n] : in.background;
            const int32_t segment = leaf.segment && in.segments ? leaf.segment->getValue(n) : 0;
            result = segment > 0 ? in.update(stencil, withSegmentShare(unary, in.segments->share(segment), in.thetaSegment), scratch)
                                 : in.update(stencil, unary, scratch);
        }
        if (result == old) return;
        outcome.changed = true;
        q[n] = padded[paddedIndex(n, in.padding)] = result;
        const ClassDistribution before = ClassDistribution::unpack(old), after = ClassDistribution::unpack(result);
        if (after.top() != before.top()) ++outcome.labelChanges;
        outcome.maxChange = std::max(outcome.maxChange, largestChange(before, after));
    });
    return outcome;
}

/// Sweeps the leaves blocks.keyed[block.first, block.second) in this step's order into @a outcomes.
void sweepBlock(const StepInputs& in, const std::vector<int32_t>& scheduled, const SweepBlocks& blocks, std::pair<size_t, size_t> block,
                bool backwards, StepScratch& scratch, std::vector<LeafOutcome>& outcomes)
{
    const auto [begin, end] = block;
    // The r-th leaf of the block in sweep order, as an index into scheduled.
    const auto sweptAt = [&](size_t r) { return blocks.keyed[backwards ? begin + end - 1 - r : r].second; };
    const auto tableOf = [&](int32_t leaf) { return in.neighbourQ + size_t(leaf) * in.neighbourCells; };
    for (size_t r = begin; r < end; ++r) {
        const size_t s = sweptAt(r);
        const int32_t next = r + 1 < end ? scheduled[sweptAt(r + 1)] : -1;
        in.fillPadded(tableOf(scheduled[s]), next >= 0 ? tableOf(next) : nullptr, in.reachLeaves, in.padding, scratch.paddedQ.data());
        if (r + 2 < end) __builtin_prefetch(&in.leaves[scheduled[sweptAt(r + 2)]]);
        if (next >= 0 && !in.leaves[next].edges.empty()) __builtin_prefetch(in.leaves[next].edges.data());
        outcomes[s] = sweepLeaf(in, in.leaves[scheduled[s]], backwards, scratch);
    }
}

} // namespace

std::vector<int32_t> scheduledLeaves(const std::vector<BandLeaf>& leaves, const openvdb::CoordBBox* region)
{
    std::vector<int32_t> scheduled;
    for (size_t i = 0; i < leaves.size(); ++i) {
        if (!leaves[i].pending) continue;
        if (region && !region->hasOverlap(leaves[i].q->getNodeBoundingBox())) continue;
        scheduled.push_back(static_cast<int32_t>(i));
    }
    return scheduled;
}

std::vector<LeafOutcome> sweep(const StepInputs& in, const std::vector<int32_t>& scheduled, bool backwards)
{
    const SweepBlocks blocks = sweepBlocks(in.leaves, scheduled, in.reachLeaves);
    const size_t side = size_t(kLeafDim + 2 * in.padding);
    std::vector<LeafOutcome> outcomes(scheduled.size());
    tbb::enumerable_thread_specific<StepScratch> scratchPool;
    for (const auto& colour : blocks.colours)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, colour.size()), [&](const tbb::blocked_range<size_t>& range) {
            StepScratch& scratch = scratchPool.local();
            scratch.neighbourQ.resize(size_t(in.stencilSize));
            scratch.neighbourLambda.resize(size_t(in.stencilSize));
            scratch.paddedQ.resize(side * side * side);
            for (size_t b = range.begin(); b < range.end(); ++b) sweepBlock(in, scheduled, blocks, colour[b], backwards, scratch, outcomes);
        });
    return outcomes;
}

MeanFieldStepStats finishStep(std::vector<BandLeaf>& leaves, const std::vector<int32_t>& scheduled,
                              const std::vector<LeafOutcome>& outcomes, const int32_t* neighbourLeaves, size_t cells)
{
    MeanFieldStepStats stats;
    stats.leavesVisited = scheduled.size();
    for (size_t s = 0; s < scheduled.size(); ++s) {
        BandLeaf& leaf = leaves[size_t(scheduled[s])];
        leaf.pending = leaf.dirty = false;
        stats.voxelsUpdated += outcomes[s].updated;
        stats.changedLabels += outcomes[s].labelChanges;
        stats.largestChange = std::max(stats.largestChange, outcomes[s].maxChange / 255.0f);
    }
    for (size_t s = 0; s < scheduled.size(); ++s) {
        if (!outcomes[s].changed) continue;
        leaves[size_t(scheduled[s])].qChanged = true;
        for (size_t t = 0; t < cells; ++t)
            if (const int32_t n = neighbourLeaves[size_t(scheduled[s]) * cells + t]; n >= 0) leaves[size_t(n)].pending = true;
    }
    return stats;
}

} // namespace vdbpaint::internal
