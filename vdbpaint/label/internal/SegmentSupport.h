#pragma once
/// @file SegmentSupport.h
/// @brief Internal: the segment-consistency term of the mean-field solver. Not part of the public
/// API; include MeanFieldSolver.h instead.
///
/// Every band voxel of a surface segment (scene.segment) is pulled towards the classes its segment
/// already holds: its energy for class l gains theta_s * S_s(l), where S_s(l) is the mean of
/// Q_j(l) over the segment's band voxels j; in a segment that holds user labels, the share of
/// its user-labelled voxels that have class l instead (what the user said about the segment wins
/// over what spread into it, as a click labels a segment in ScanNet's annotation tool). This is the mean-field message of a Potts potential
/// over the segment's voxels, the linear case of the robust P^n Potts potential (Kohli, Ladicky
/// and Torr 2009) as mean-field handles it (Vineet, Warrell and Torr 2012), with the sum made a
/// mean so that theta_s means the same for any segment size. Background (class 0) takes no part,
/// as in the pairwise sums: an unlabelled segment pulls towards nothing.
///
/// The supports are updated before each step from the leaves whose Q changed in the steps before;
/// the leaves of a segment whose support moved by more than the tolerance are scheduled again.

#include "vdbpaint/label/internal/BandLeaf.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <array>
#include <vector>

namespace vdbpaint::internal {

/// The classes a segment holds, the largest shares first (S_s(l) above, 0..1).
struct SegmentShare {
    int count = 0;
    std::array<uint8_t, ClassDistribution::kSlots> classes{};
    std::array<float, ClassDistribution::kSlots> shares{};
};

class SegmentSupports {
public:
    /// Links @a leaves to the leaves of @a segments (BandLeaf::segment) and computes every support.
    SegmentSupports(const openvdb::Int32Tree& segments, std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user);

    /// Recomputes the supports of the segments with a voxel in a leaf marked BandLeaf::qChanged
    /// (and clears the marks); schedules (pending and dirty) the leaves of each segment whose
    /// support moved by more than @a tolerance.
    void update(std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user, float tolerance);

    /// The support of @a segment (empty for an id the band held none of when linked).
    const SegmentShare& share(int32_t segment) const
    {
        static const SegmentShare kNone;
        return size_t(segment) < mShares.size() ? mShares[size_t(segment)] : kNone;
    }

private:
    /// @a user: the user labels (null: none).
    SegmentShare compute(int32_t segment, const std::vector<BandLeaf>& leaves, const openvdb::Int32Tree* user) const;

    std::vector<SegmentShare> mShares;               ///< by segment id (0: no segment, empty)
    std::vector<std::vector<int32_t>> mLeavesOf;     ///< by segment id: the band leaves holding its voxels
};

/// @a base with each class of @a share made cheaper by @a theta times its share (classes @a base
/// does not list are added while there is room, starting from its otherCost).
inline UnaryCosts withSegmentShare(const UnaryCosts& base, const SegmentShare& share, float theta)
{
    UnaryCosts out = base;
    for (int s = 0; s < share.count; ++s) {
        int k = 0;
        while (k < out.count && out.classes[size_t(k)] != share.classes[size_t(s)]) ++k;
        if (k == out.count) {
            if (out.count == UnaryCosts::kMaxListed) continue;
            out.classes[size_t(k)] = share.classes[size_t(s)];
            out.costs[size_t(k)] = out.otherCost;
            ++out.count;
        }
        out.costs[size_t(k)] -= theta * share.shares[size_t(s)];
    }
    return out;
}

} // namespace vdbpaint::internal
