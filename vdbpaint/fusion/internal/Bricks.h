#pragma once
/// @file Bricks.h
/// @brief Internal: the 4^3-voxel bricks fusion works in, and the band's leaves as sets of them.
/// Not part of the public API; include TsdfIntegrator.h instead.
///
/// A grid leaf (LeafT::DIM^3 voxels) is 2x2x2 bricks. Fusion allocates and updates whole bricks:
/// a brick column (kBrickDim voxels along z) fills one 4-lane SIMD register.

#include <openvdb/openvdb.h>

#include <cstdint>

namespace vdbpaint::internal {

using LeafT = openvdb::FloatTree::LeafNodeType;
using ColorLeafT = openvdb::Vec3fTree::LeafNodeType;
using RecordLeafT = openvdb::Int64Tree::LeafNodeType;

constexpr openvdb::Index kBrickLog2Dim = 2;
constexpr int kBrickDim = 1 << kBrickLog2Dim;                            ///< voxels along a brick's side
constexpr openvdb::Index kLeafBrickLog2Dim = LeafT::LOG2DIM - kBrickLog2Dim; ///< log2 of bricks along a leaf's side
constexpr int kLeafBrickDim = 1 << kLeafBrickLog2Dim;                    ///< bricks along a leaf's side (2)
constexpr int kLeafBricks = kLeafBrickDim * kLeafBrickDim * kLeafBrickDim; ///< bricks in a leaf (8)

/// Offset of local coordinate @a c in a cube 2^@a log2Dim cells a side, in LeafT::coordToOffset's
/// x-major order.
inline int cubeOffset(const openvdb::Coord& c, openvdb::Index log2Dim)
{
    return (c.x() << 2 * log2Dim) | (c.y() << log2Dim) | c.z();
}

/// The brick with bit @a index in a BandLeaf (x-major: 4 bx + 2 by + bz) -> its first voxel,
/// relative to the leaf's origin.
inline openvdb::Coord brickOrigin(int index)
{
    const int mask = kLeafBrickDim - 1;
    return openvdb::Coord(index >> 2 * kLeafBrickLog2Dim, (index >> kLeafBrickLog2Dim) & mask, index & mask)
           << kBrickLog2Dim;
}

/// A leaf the truncation band passes through, and which of its bricks it touches (bit
/// cubeOffset(brick, kLeafBrickLog2Dim) set for each).
struct BandLeaf {
    openvdb::Coord origin;
    uint8_t bricks;
};
static_assert(kLeafBricks == 8, "a leaf's bricks are the 8 bits of BandLeaf::bricks");

} // namespace vdbpaint::internal
