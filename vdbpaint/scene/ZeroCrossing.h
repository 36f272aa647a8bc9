#pragma once
/// @file ZeroCrossing.h
/// @brief Where a float grid's trilinear interpolation crosses zero, over its active voxels.
///
/// @code
/// const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
/// if (auto q = ontoZeroCrossing(acc, index)) distance = (*q - index).length() * voxelSize;
/// @endcode
///
/// Used to re-distance the fused surface on its own zero crossing (export/Surface.h) and to
/// measure how far two grids' crossings lie apart (eval/SurfaceAccuracy.h). Only cells whose 8
/// corners are active count: the unobserved space behind a fused band makes no crossing.

#include <openvdb/openvdb.h>

#include <optional>

namespace vdbpaint {

/// Whether the 8 voxels of the cell around @a index (index space) are active.
bool cornersActive(const openvdb::FloatGrid::ConstAccessor& acc, const openvdb::Vec3d& index);

/// The trilinear interpolation at @a index; its gradient (grid units per voxel) in @a gradient.
double sampleWithGradient(const openvdb::FloatGrid::ConstAccessor& acc, const openvdb::Vec3d& index,
                          openvdb::Vec3d& gradient);

/// @a index moved onto the zero crossing by Newton steps along the gradient (at most one voxel
/// each; converged when a step is below 1e-4 voxels). Nothing when a step reaches a cell with an
/// inactive corner, the gradient vanishes, or 16 steps do not converge.
std::optional<openvdb::Vec3d> ontoZeroCrossing(const openvdb::FloatGrid::ConstAccessor& acc, openvdb::Vec3d index);

} // namespace vdbpaint
