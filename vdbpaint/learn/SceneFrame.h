#pragma once
/// @file SceneFrame.h
/// @brief The world up vector and the dominant horizontal surface (the floor) of a scene, for the
/// normal-up angle and height features (paper section 6.3).
///
/// Estimator (deterministic: integer histograms, sums in leaf order):
/// 1. Surface voxels: active sdf voxels with |sdf| < voxelSize / 2 and a non-degenerate gradient
///    (central differences, one-sided at the edge of the active set); their unit normals point
///    into free space (sdf is positive in front).
/// 2. Up, when not given: the normals are counted in a cube-map histogram (6 x 17 x 17 bins, one
///    centred on each axis). Each bin direction a is scored by twice the normals facing it
///    (n.a >= cos 15 deg: floor, table tops) plus those perpendicular to it (|n.a| <= sin 15 deg:
///    walls, sides of furniture); the best bin (first on ties) is refined by the mean of the
///    normals within 15 deg of it, then within 10 deg of that. In a scan of a room the floor is
///    the largest horizontal surface and the walls are perpendicular to it, so a wall's axis
///    scores below up (a floor alone: up scores 2N, a horizontal axis N); the facing term decides
///    the sign (floors are seen from above; a scan dominated by a ceiling would give up = down).
///    Applications with a known gravity direction should pass it (`--up x,y,z`).
/// 3. Floor height: the heights up.p (metres) of the surface voxels facing up (n.up >= cos 15
///    deg) in bins of one voxel; support of a bin = its count plus its two neighbours'. The floor
///    is the lowest bin with at least a quarter of the largest support (so low clutter is not
///    taken, nor a large table above it), moved up to the local maximum of the counts, and refined
///    to the mean height of the voxels within one bin of it. Without any up-facing surface voxel:
///    the lowest surface voxel; without any surface voxel: 0.

#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>

#include <optional>
#include <string>

namespace vdbpaint {

struct SceneFrame {
    Eigen::Vector3f up{0.0f, 0.0f, 1.0f}; ///< unit, world coordinates
    float floorHeight = 0.0f;             ///< up . p of the floor, metres (p world position)
    bool upEstimated = false;             ///< true: up was estimated, not given
    size_t surfaceVoxels = 0;             ///< surface voxels the estimate used
};

/// The frame of @a scene: @a up when given (normalised; the floor is still estimated), else the
/// estimate of the file comment. Deterministic, TBB-parallel.
/// @throw InputError when @a up is zero or not finite, or when up must be estimated and the scene
/// has no surface voxel.
SceneFrame estimateSceneFrame(const Scene& scene, std::optional<Eigen::Vector3f> up = std::nullopt);

/// Columns: the world-space step of one index step along x, y, z (the Jacobian of a linear
/// transform's index -> world map).
Eigen::Matrix3d indexToWorldJacobian(const openvdb::math::Transform& xform);

/// Parses "x,y,z" (three finite numbers, not all 0) into a unit vector.
/// @throw InputError naming @a text otherwise.
Eigen::Vector3f parseUpVector(const std::string& text);

} // namespace vdbpaint
