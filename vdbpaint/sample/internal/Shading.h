#pragma once
/// @file Shading.h
/// @brief Internal: the procedural textures and the fixed lighting of a scene's surfaces.
/// Not part of the public API; SyntheticScene::intersect() returns the shaded colour.

#include "vdbpaint/sample/internal/SceneData.h"

#include <Eigen/Core>

namespace vdbpaint::sample::internal {

/// Textures are looked up this far inside the surface, so cell boundaries that coincide with a
/// face (a checker on the z = 0 floor) do not flicker with rounding.
constexpr double kTextureInset = 1e-5;

/// The textured colour (0..1 RGB) of @a p at world point @a q.
Eigen::Vector3f albedo(const Primitive& p, const Eigen::Vector3d& q);

/// Ambient plus one directional light from above: fixed in the world, so every view sees the
/// same colour at a point (fusion averages colours across views). @a normal is unit length.
float shading(const Eigen::Vector3d& normal);

} // namespace vdbpaint::sample::internal
