#pragma once
/// @file BandAllocation.h
/// @brief Internal: which leaves, and which bricks of them, the truncation band of a frame
/// passes through (pass 1 of TsdfIntegrator::integrate). Not part of the public API; include
/// TsdfIntegrator.h instead.

#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/fusion/internal/Bricks.h"

#include <vector>

namespace vdbpaint::internal {

/// The leaves (and bricks of leaves) within @a truncation (metres) of the surface that @a frame's
/// depth measures, at @a voxelSize (metres). Each @c pixelStride block of depth pixels casts one
/// ray through its centre at the middle of its valid depths (two, at its nearest and farthest,
/// where they differ by more than the truncation: an occluding edge), sampled half a brick apart
/// from d - truncation to d + truncation; where the block's footprint exceeds a brick its pixels
/// cast rays more densely. Leaves come in a mask tree's order: consecutive leaves are neighbours
/// in space.
std::vector<BandLeaf> bandLeaves(const RgbdFrame& frame, const FusionParams& params, double voxelSize,
                                 double truncation);

} // namespace vdbpaint::internal
