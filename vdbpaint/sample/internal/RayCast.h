#pragma once
/// @file RayCast.h
/// @brief Internal: exact ray intersection with the analytic primitives of a scene.
/// Not part of the public API; use SyntheticScene::intersect() instead.

#include "vdbpaint/sample/internal/SceneData.h"

#include <Eigen/Core>

#include <optional>

namespace vdbpaint::sample::internal {

struct SurfaceHit {
    double distance;
    Eigen::Vector3d normal; ///< unit, not yet oriented
};

struct Ray {
    Ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d) : origin(o), dir(d), invDir(d.cwiseInverse()) {}
    Eigen::Vector3d origin, dir;
    Eigen::Vector3d invDir; ///< 1 / dir, infinite for a zero component (slab tests multiply by it)
};

/// Whether the ray enters @a box (or starts inside it) nearer than @a maxDistance: a cheap
/// rejection before exact tests.
bool reachesBox(const Eigen::AlignedBox3d& box, const Ray& ray, double maxDistance);

/// The surface of @a p the ray meets first at a distance in (0, maxDistance), if any; from inside
/// a closed primitive, the surface it leaves through.
std::optional<SurfaceHit> intersectPrimitive(const Primitive& p, const Ray& ray, double maxDistance);

} // namespace vdbpaint::sample::internal
