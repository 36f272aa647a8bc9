#pragma once
/// @file SdfGradient.h
/// @brief The gradient of the "sdf" grid at a voxel, in index space (sdf units per voxel).
///
/// @code
/// const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
/// const openvdb::Vec3f g = sdfGradient(acc, ijk); // points into free space (sdf > 0 in front)
/// const openvdb::Vec3f b = bandSdfGradient(acc, ijk, acc.getValue(ijk)); // observed voxels only
/// @endcode
///
/// Other gradients in the library differ on purpose: the ray caster differentiates the trilinear
/// field at the sub-voxel hit point, and the voxel features (learn/VoxelOrientedPatch.cpp) take
/// bandSdfGradient's differences from their table of leaf buffers.

#include <openvdb/math/Operators.h>
#include <openvdb/Types.h>

namespace vdbpaint {

/// Central differences of the nearest voxels, (s(i + 1) - s(i - 1)) / 2 along each axis
/// (OpenVDB's ISGradient<CD_2ND>); unobserved neighbours read as the grid's background or tiles.
template <typename AccessorT>
openvdb::Vec3f sdfGradient(const AccessorT& sdf, const openvdb::Coord& ijk)
{
    return openvdb::math::ISGradient<openvdb::math::CD_2ND>::result(sdf, ijk);
}

/// The gradient from observed (active) voxels only, for voxels at the edge of the band where a
/// neighbour's background value would tilt the normal: central differences where both neighbours
/// along an axis are active, one-sided differences with the voxel's own value @a centre where one
/// is, 0 where neither is.
template <typename AccessorT>
openvdb::Vec3f bandSdfGradient(const AccessorT& sdf, const openvdb::Coord& ijk, float centre)
{
    openvdb::Vec3f g;
    for (int axis = 0; axis < 3; ++axis) {
        openvdb::Coord lo = ijk, hi = ijk;
        lo[axis] -= 1;
        hi[axis] += 1;
        float sLo = 0.0f, sHi = 0.0f;
        const bool onLo = sdf.probeValue(lo, sLo), onHi = sdf.probeValue(hi, sHi);
        g[axis] = onLo && onHi ? 0.5f * (sHi - sLo) : onHi ? sHi - centre : onLo ? centre - sLo : 0.0f;
    }
    return g;
}

} // namespace vdbpaint
