#pragma once
/// @file MeanFieldSchedule.h
/// @brief Internal: which leaves and voxels a mean-field step updates, and in what order. Not part
/// of the public API; include MeanFieldSolver.h instead.
///
/// A step is one Gauss-Seidel sweep by blocks of leaves: the scheduled leaves are grouped into
/// blocks of B^3 leaves (B = max(4, reach in leaves)), and each block is swept by one task, leaf
/// after leaf and voxel after voxel, in place, forwards on even steps and backwards on odd ones.
/// Blocks whose coordinates agree modulo 2 are at least B leaves apart and cannot see each other,
/// so the 8 block colours run one after another, each colour's blocks in parallel: no races, the
/// same result for any thread count. Labels travel across a whole block per sweep, and a block's
/// neighbourhood stays in cache while it is swept. Within a leaf that is not dirty, voxels at
/// least as confident as StepInputs::quantumConfident are skipped.
///
/// @code
/// const std::vector<int32_t> scheduled = scheduledLeaves(leaves, region);
/// const std::vector<LeafOutcome> outcomes = sweep(inputs, scheduled, backwards);
/// const MeanFieldStepStats stats = finishStep(leaves, scheduled, outcomes, neighbourLeaves, cells);
/// @endcode

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/label/internal/BandLeaf.h"
#include "vdbpaint/label/internal/SegmentSupport.h"
#include "vdbpaint/label/internal/VoxelUpdate.h"

#include <memory>
#include <vector>

namespace vdbpaint::internal {

/// What a step's leaf sweeps read.
struct StepInputs {
    const BandLeaf* leaves;          ///< the solver's leaf records
    const int64_t* const* neighbourQ; ///< per leaf, its neighbour positions' Q (PaddedQFill's table)
    size_t neighbourCells;           ///< positions per leaf: (2 reachLeaves + 1)^3
    int reachLeaves;                 ///< neighbour leaves within reach along each axis
    int padding;                     ///< the stencil's reach in voxels along any axis
    const int32_t* paddedOffsets;    ///< per stencil offset: its index step in the padded block
    int stencilSize;
    PaddedQFill fillPadded;
    VoxelUpdate update;
    const std::vector<std::shared_ptr<const UnarySource>>* sources; ///< in order: later ones override
    const openvdb::Int32Tree* userTree; ///< user labels (eq. 6), clamped; null: none
    UnaryCosts background;              ///< eq. (5): the unary where no source covers a voxel
    int quantumConfident;               ///< confidence skipping: top-class quanta at least this are left alone
    const SegmentSupports* segments;    ///< the segment term's supports; null: off
    float thetaSegment;                 ///< its weight
};

/// What the sweep of one leaf did.
struct LeafOutcome {
    bool changed = false;
    size_t updated = 0;      ///< voxels whose Q was recomputed
    size_t labelChanges = 0; ///< voxels whose MPM label changed
    int maxChange = 0;       ///< largest change of any Q_i(l), in quanta
};

/// Index of the voxel at leaf offset @a n in a padded block of padding @a pad (see PaddedQFill).
inline int paddedIndex(int n, int pad)
{
    const int side = kLeafDim + 2 * pad;
    const openvdb::Coord c = QLeaf::offsetToLocalCoord(openvdb::Index(n));
    return ((c.x() + pad) * side + c.y() + pad) * side + c.z() + pad;
}

/// The pending leaves of @a leaves (meeting @a region where it is given), as indices into it.
std::vector<int32_t> scheduledLeaves(const std::vector<BandLeaf>& leaves, const openvdb::CoordBBox* region);

/// One sweep over the @a scheduled leaves (indices into inputs.leaves), backwards or forwards;
/// updates their Q in place. Returns each scheduled leaf's outcome, in the order of @a scheduled.
std::vector<LeafOutcome> sweep(const StepInputs& inputs, const std::vector<int32_t>& scheduled, bool backwards);

/// Ends a step: the scheduled leaves are no longer pending nor dirty, and a leaf that changed makes
/// its neighbourhood pending (@a neighbourLeaves: per leaf, its @a cells neighbour positions'
/// indices into @a leaves, -1 none). Returns the step's stats.
MeanFieldStepStats finishStep(std::vector<BandLeaf>& leaves, const std::vector<int32_t>& scheduled,
                              const std::vector<LeafOutcome>& outcomes, const int32_t* neighbourLeaves, size_t cells);

} // namespace vdbpaint::internal
