#include "vdbpaint/label/internal/SegmentSupport.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace vdbpaint::internal {

SegmentSupports::SegmentSupports(const openvdb::Int32Tree& segments, std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user)
{
    int32_t largest = 0;
    for (size_t i = 0; i < leaves.size(); ++i) {
        leaves[i].segment = segments.probeConstLeaf(leaves[i].q->origin());
        if (!leaves[i].segment) continue;
        std::vector<int32_t> ids;
        for (auto it = leaves[i].segment->cbeginValueOn(); it; ++it)
            if (*it > 0 && leaves[i].q->isValueOn(it.pos())) ids.push_back(*it);
        std::sort(ids.begin(), ids.end());
        ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
        if (!ids.empty() && ids.back() > largest) {
            largest = ids.back();
            mLeavesOf.resize(size_t(largest) + 1);
        }
        for (int32_t id : ids) mLeavesOf[size_t(id)].push_back(int32_t(i));
    }
    mShares.resize(mLeavesOf.size());
    tbb::parallel_for(size_t(1), mShares.size(), [&](size_t s) { mShares[s] = compute(int32_t(s), leaves, user); });
}

namespace {
/// Adds @a amount to the sum of class @a cls in @a sums.
void addTo(std::vector<std::pair<uint8_t, uint32_t>>& sums, uint8_t cls, uint32_t amount)
{
    auto sum = std::find_if(sums.begin(), sums.end(), [&](const auto& e) { return e.first == cls; });
    if (sum == sums.end()) sums.emplace_back(cls, amount);
    else sum->second += amount;
}
} // namespace

SegmentShare SegmentSupports::compute(int32_t segment, const std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user) const
{
    // Per class, summed quanta of Q and user-labelled voxels (integers: exact in any order).
    std::vector<std::pair<uint8_t, uint32_t>> sums, painted;
    uint32_t voxels = 0, paintedVoxels = 0;
    for (int32_t l : mLeavesOf[size_t(segment)]) {
        const BandLeaf& leaf = leaves[size_t(l)];
        const openvdb::Int32Tree::LeafNodeType* userLeaf = user ? user->probeConstLeaf(leaf.q->origin()) : nullptr;
        for (auto it = leaf.segment->cbeginValueOn(); it; ++it) {
            if (*it != segment || !leaf.q->isValueOn(it.pos())) continue;
            ++voxels;
            if (userLeaf && userLeaf->isValueOn(it.pos()) && userLeaf->getValue(it.pos()) > 0) {
                addTo(painted, uint8_t(userLeaf->getValue(it.pos())), 255u);
                ++paintedVoxels;
            }
            const ClassDistribution d = ClassDistribution::unpack(leaf.q->getValue(it.pos()));
            for (int s = 0; s < ClassDistribution::kSlots && d.quanta[size_t(s)]; ++s)
                if (d.classes[size_t(s)] != 0) addTo(sums, d.classes[size_t(s)], d.quanta[size_t(s)]);
        }
    }
    if (paintedVoxels > 0) {
        sums.swap(painted);
        voxels = paintedVoxels;
    }
    std::sort(sums.begin(), sums.end(), [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
    SegmentShare share;
    for (const auto& [cls, sum] : sums) {
        if (share.count == ClassDistribution::kSlots) break;
        share.classes[size_t(share.count)] = cls;
        share.shares[size_t(share.count++)] = float(sum) / (255.0f * float(std::max(voxels, 1u)));
    }
    return share;
}

namespace {
/// The largest difference of any class's share between @a a and @a b.
float largestMove(const SegmentShare& a, const SegmentShare& b)
{
    const auto shareOf = [](const SegmentShare& s, uint8_t cls) {
        for (int k = 0; k < s.count; ++k)
            if (s.classes[size_t(k)] == cls) return s.shares[size_t(k)];
        return 0.0f;
    };
    float move = 0.0f;
    for (int k = 0; k < a.count; ++k) move = std::max(move, std::abs(a.shares[size_t(k)] - shareOf(b, a.classes[size_t(k)])));
    for (int k = 0; k < b.count; ++k) move = std::max(move, std::abs(b.shares[size_t(k)] - shareOf(a, b.classes[size_t(k)])));
    return move;
}
} // namespace

void SegmentSupports::update(std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user, float tolerance)
{
    std::vector<int32_t> stale;
    for (BandLeaf& leaf : leaves) {
        if (!leaf.qChanged) continue;
        leaf.qChanged = false;
        if (!leaf.segment) continue;
        for (auto it = leaf.segment->cbeginValueOn(); it; ++it)
            if (*it > 0 && size_t(*it) < mShares.size()) stale.push_back(*it);
    }
    std::sort(stale.begin(), stale.end());
    stale.erase(std::unique(stale.begin(), stale.end()), stale.end());
    std::vector<SegmentShare> fresh(stale.size());
    tbb::parallel_for(size_t(0), stale.size(), [&](size_t i) { fresh[i] = compute(stale[i], leaves, user); });
    for (size_t i = 0; i < stale.size(); ++i) {
        SegmentShare& old = mShares[size_t(stale[i])];
        if (largestMove(old, fresh[i]) <= tolerance) continue;
        old = fresh[i];
        for (int32_t l : mLeavesOf[size_t(stale[i])]) leaves[size_t(l)].pending = leaves[size_t(l)].dirty = true;
    }
}

} // namespace vdbpaint::internal
