#pragma once
/// @file IsotropicStencil.h
/// @brief Internal: the mean-field solver's stencil, the neighbourhood ball or (fast solver) an
/// isotropic sample of it. Not part of the public API; include MeanFieldSolver.h instead.
///
/// @code
/// const std::vector<StencilOffset> stencil = meanFieldStencil(params, scene.voxelSize());
/// @endcode

#include "vdbpaint/label/MeanFieldSolver.h"

#include <array>
#include <cstddef>
#include <vector>

namespace vdbpaint::internal {

/// One neighbour of a voxel, in voxels, with its position kernel exp(-|p_i - p_j|^2 / 2 sigma_p^2).
struct StencilOffset {
    int dx, dy, dz;
    float positionKernel;
};

/// The offsets within @a params.radius of a voxel (itself excluded); for the fast method, when
/// there are more than params.fastStencilSize, their isotropicSample. Sorted x-major (the memory
/// order of the neighbours: the messages are integer sums, so the order only changes the cache
/// behaviour). @a voxel: the voxel size in metres.
/// @throw InputError when the radius gives no offset.
std::vector<StencilOffset> meanFieldStencil(const MeanFieldParams& params, double voxel);

/// The radius of the neighbourhood ball in whole voxels.
int ballReach(const MeanFieldParams& params, double voxel);

/// The fast solver's stencil: the 6 face neighbours and @a pairs pairs +-o of the other @a ball
/// offsets (@a reach: the ball's radius in voxels), chosen so that the sample is as isotropic as
/// the ball. Criterion: for every direction n (a fixed Fibonacci hemisphere) and every distance t
/// along it, the share of stencil offsets with o.n > t should be the ball's share. That share is
/// how much of a neighbourhood a label front at distance t covers, so it sets how fast fronts
/// advance and where two of them meet; a random sample moves them differently in different
/// directions. Symmetric (o and -o): a one-sided sample would let labels spread faster one way,
/// and move the boundaries where two classes compete. Greedy selection, then the best swap of
/// each chosen pair until none lowers the squared error. Deterministic; returns indices into
/// @a ball.
std::vector<size_t> isotropicSample(const std::vector<std::array<int, 3>>& ball, int reach, size_t pairs);

} // namespace vdbpaint::internal
