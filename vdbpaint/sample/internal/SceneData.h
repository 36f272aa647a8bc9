#pragma once
/// @file SceneData.h
/// @brief Internal: the parsed form of a scene description, shared by the parser, the ray caster
/// and SyntheticScene. Not part of the public API; include SyntheticScene.h instead.

#include "vdbpaint/scene/ClassTable.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

namespace vdbpaint::sample::internal {

enum class Shape { Box, Sphere, Cylinder, Plane };
enum class Pattern { Plain, Checker, Stripes, Noise };

struct Texture {
    Pattern pattern = Pattern::Plain;
    double scale = 1.0;   ///< checker cell / noise feature size / stripe pair period, metres
    int axis = 0;         ///< stripes: the coordinate they vary along
    double amplitude = 0; ///< noise: relative brightness variation
    Eigen::Vector3f color2 = Eigen::Vector3f::Zero();
};

struct Primitive {
    Shape shape = Shape::Box;
    /// Box: the box. Plane: the rectangle (flat along `axis`). Sphere, cylinder: their bounds,
    /// used to skip the exact test for rays that miss them.
    Eigen::AlignedBox3d bounds;
    Eigen::Vector3d center = Eigen::Vector3d::Zero(); ///< sphere centre; cylinder axis at (x, y)
    double radius = 0;
    int axis = 2; ///< plane: the axis it is flat along
    Eigen::Vector3f color = Eigen::Vector3f::Zero();
    Texture texture;
    int classId = 0, instanceId = 0;
};

struct OrbitPath {
    Eigen::Vector2d center{0.0, 0.0};
    double radius = 1.7;
    double height = 1.5;
    double heightVariation = 0.15;
    Eigen::Vector3d target{0.0, 0.0, 0.5};
};

/// The primitives of one instance, contiguous in SceneData::primitives, and their joint bounds:
/// a ray that misses the bounds skips them all (a chair is six boxes).
struct InstanceGroup {
    Eigen::AlignedBox3d bounds;
    size_t begin = 0, end = 0;
};

struct SceneData {
    ClassTable classes;
    std::vector<Primitive> primitives; ///< sorted by instance id
    std::vector<InstanceGroup> groups;
    OrbitPath path;
};

} // namespace vdbpaint::sample::internal
