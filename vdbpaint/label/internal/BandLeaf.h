#pragma once
/// @file BandLeaf.h
/// @brief Internal: the mean-field solver's record of one band leaf, and the leaf geometry its
/// parts share. Not part of the public API; include MeanFieldSolver.h instead.

#include "vdbpaint/label/Unary.h"

#include <openvdb/openvdb.h>

#include <cstdint>
#include <vector>

namespace vdbpaint::internal {

using QLeaf = openvdb::Int64Tree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3fTree::LeafNodeType;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using LabelLeaf = openvdb::Int32Tree::LeafNodeType;

/// Every grid the solver reads has leaves of this geometry (offsets x-major, as QLeaf::coordToOffset).
constexpr int kLeafDim = int(QLeaf::DIM);
constexpr int kLeafLog2Dim = int(QLeaf::LOG2DIM);
constexpr int kLeafVoxels = int(QLeaf::SIZE);

/// The leaf holding index coordinate @a v along one axis, relative to the leaf of 0 (floor(v / kLeafDim)).
inline int leafStep(int v) { return v >> kLeafLog2Dim; }

/// Index, in a leaf's table of its (2 @a reachLeaves + 1)^3 neighbour positions (x-major), of the
/// leaf @a step leaves away (each component within +-reachLeaves); the leaf itself is at step 0.
inline int neighbourCell(const openvdb::Coord& step, int reachLeaves)
{
    const int width = 2 * reachLeaves + 1;
    return ((step.x() + reachLeaves) * width + step.y() + reachLeaves) * width + step.z() + reachLeaves;
}

/// The inverse of neighbourCell: the step, in leaves, of table position @a cell.
inline openvdb::Coord neighbourStep(int cell, int reachLeaves)
{
    const int width = 2 * reachLeaves + 1;
    return openvdb::Coord(cell / (width * width) - reachLeaves, (cell / width) % width - reachLeaves, cell % width - reachLeaves);
}

/// One leaf of Q (scene.labelQ) with what the steps read beside it.
struct BandLeaf {
    QLeaf* q = nullptr;
    const Vec3Leaf* color = nullptr;
    const Vec3Leaf* normal = nullptr;
    const LabelLeaf* segment = nullptr; ///< scene.segment's leaf here, when the segment term is on
    /// Cached pairwise weights: for the k-th band voxel of the leaf (in offset order), the stencil
    /// offsets' encoded lambda_ij at [k * stencil size, (k + 1) * stencil size).
    std::vector<uint8_t> edges;
    int bandCount = 0;
    bool pending = true; ///< its inputs changed since it was last computed
    bool dirty = true;   ///< edited or new: no confidence skipping
    bool qChanged = true; ///< its Q changed since the segment supports were last updated
};

} // namespace vdbpaint::internal
