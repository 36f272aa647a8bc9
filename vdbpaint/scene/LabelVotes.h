#pragma once
/// @file LabelVotes.h
/// @brief Per-voxel majority votes of integer ids (classes, instances) from surface points.
///
/// Shared by ScanImport (a labelled scan's points) and LabelImageFusion (the pixels of a
/// sequence's label images): each point casts one vote for the voxel that holds it.

#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vdbpaint {

/// One point's vote: its voxel and an id > 0.
struct LabelVote {
    openvdb::Coord ijk;
    int32_t id;
    bool operator<(const LabelVote& o) const { return ijk < o.ijk || (ijk == o.ijk && id < o.id); }
};

/// An Int32 grid named @a name on @a transform (background 0) whose active voxels are those
/// with votes, each holding its most voted id; of ids with equally many votes the smallest wins.
/// @a votes is sorted in place.
openvdb::Int32Grid::Ptr majorityVoteGrid(std::vector<LabelVote>& votes, const openvdb::math::Transform::Ptr& transform,
                                         const std::string& name);

} // namespace vdbpaint
