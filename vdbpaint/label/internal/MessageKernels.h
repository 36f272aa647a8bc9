#pragma once
/// @file MessageKernels.h
/// @brief Internal: the pairwise messages of the mean-field update, summed over a voxel's stencil
/// in a padded block of Q. Not part of the public API; include MeanFieldSolver.h instead.
///
/// @code
/// const PaddedQFill fill = paddedQFill(padding);
/// fill(neighbourQ, nullptr, reachLeaves, padding, padded.data()); // the leaf's Q and its surroundings
/// const MessageKernel messages = messageKernel(true, stencilSize);
/// int touchedCount = 0;
/// const int inBand = messages({padded.data() + paddedIndex, paddedOffsets, edges, stencilSize}, scratch, touchedCount);
/// @endcode

#include "vdbpaint/label/internal/BandLeaf.h"
#include "vdbpaint/scene/ClassTable.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbpaint::internal {

constexpr int kNumClassIds = ClassTable::kMaxId + 1;

/// Q of an absent neighbour leaf: no classes.
inline constexpr std::array<int64_t, kLeafVoxels> kEmptyLeaf{};

/// Copies the Q of a leaf and of its neighbours up to @a pad voxels away into a dense block of
/// side kLeafDim + 2 pad, x-major like a leaf, so that every stencil offset is one fixed index step.
/// @a leaves: the neighbour leaves' Q by table index ((2 @a reachLeaves + 1)^3 positions, absent:
/// kEmptyLeaf), as the steps keep them; @a next (optional): the next leaf's table, whose rows are
/// prefetched.
using PaddedQFill = void (*)(const int64_t* const* leaves, const int64_t* const* next, int reachLeaves, int pad, int64_t* padded);
/// The fill for padding @a pad: specialised for pads up to kLeafDim, generic beyond.
PaddedQFill paddedQFill(int pad);

/// One voxel's stencil: its neighbours' Q and their encoded lambda_ij.
struct VoxelStencil {
    const int64_t* q;       ///< the voxel's Q in the padded block (PaddedQFill)
    const int32_t* offsets; ///< per stencil offset: its index step in the padded block
    const uint8_t* edges;   ///< per stencil offset: encoded lambda_ij, 0 = no band neighbour
    int size;
};

/// Per-thread scratch of the kernels: a dense accumulator over class ids and the list of ids it touched.
struct MessageScratch {
    std::array<int32_t, kNumClassIds> message{}; ///< sum of (encoded lambda - 1) * quanta
    std::array<bool, kNumClassIds> isTouched{};
    std::array<uint8_t, kNumClassIds> touched{};
    std::vector<uint64_t> neighbourQ;     ///< the voxel's band neighbours' packed Q, in stencil order
    std::vector<int32_t> neighbourLambda; ///< their encoded lambda - 1
};

/// The pairwise messages of one voxel: scratch.message[id] = sum over its band neighbours j of
/// (encoded lambda_ij - 1) * quanta_j(id), for every class id other than background listed by a
/// band neighbour; those ids are appended to scratch.touched (and flagged in isTouched) in the
/// order they are first met. Returns the number of band neighbours. Integer sums: every kernel
/// gives the same messages, hence the same Q. scratch.neighbourQ and neighbourLambda must hold
/// the stencil's size.
using MessageKernel = int (*)(const VoxelStencil&, MessageScratch&, int& touchedCount);

/// Portable kernel: gathers the band neighbours, then accumulates runs of equal neighbours at once.
int messagesPortable(const VoxelStencil& v, MessageScratch& scratch, int& touchedCount);

/// The AVX-512 kernel where the CPU has it (AVX-512 F, BW, VL and BMI), @a vectorised asks for it
/// and the stencil has at most 128 offsets (the reference's at 3 voxels' radius: 122), else the
/// portable one. The vector kernel reads whole groups of 8 offsets: VoxelStencil::offsets must be
/// padded to a multiple of 8 (with any valid step, e.g. 0: the padding counts for nothing).
MessageKernel messageKernel(bool vectorised, size_t stencilSize);

} // namespace vdbpaint::internal
