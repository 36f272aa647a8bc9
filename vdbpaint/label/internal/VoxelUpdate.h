#pragma once
/// @file VoxelUpdate.h
/// @brief Internal: the mean-field update of one voxel's Q (paper eq. 10-12) from its messages and
/// its unary. Not part of the public API; include MeanFieldSolver.h instead.
///
/// @code
/// const VoxelUpdate update{messageKernel(true, stencil.size()), lambdaMax / (254.0f * 255.0f), int(scene.classes.size())};
/// const int64_t q = update(voxelStencil, unary, scratch); // packed ClassDistribution
/// @endcode

#include "vdbpaint/label/Unary.h"
#include "vdbpaint/label/internal/MessageKernels.h"

#include <array>
#include <cstdint>

namespace vdbpaint::internal {

/// A class that may take part in the voxel's Q.
struct Candidate {
    float first;    ///< energy: message - unary cost (then its exp relative to the best)
    uint8_t second; ///< class id
};

/// Per-thread scratch of the updates.
struct UpdateScratch : MessageScratch {
    std::array<Candidate, kNumClassIds> energy;
};

/// What every voxel update of a step shares.
struct VoxelUpdate {
    MessageKernel messages;
    float messageUnit; ///< encoded lambda x quanta -> lambda x probability: lambda_max / (254 * 255)
    int numClasses;    ///< classes of the table: those the unary does not list share its otherCost

    /// The voxel's new Q, packed: Q_i(l) ~ exp(-phi_i(l) + (1/N_i) sum_j lambda_ij Q_j(l)) over the
    /// classes its band neighbours list and those @a unary lists, its 4 most probable kept.
    int64_t operator()(const VoxelStencil& stencil, const UnaryCosts& unary, UpdateScratch& scratch) const;
};

} // namespace vdbpaint::internal
