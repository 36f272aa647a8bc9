#pragma once
/// @file SimulatedUser.h
/// @brief A simulated user for evaluation: one paint dab per so many ground-truth points of each
/// instance.
///
/// "Points" are the ground-truth voxels: import puts one gt voxel per scan point, merging points
/// that share a voxel. For each instance (gt_instance != 0, in increasing id order) with n voxels,
/// ceil(n / pointsPerDab) dabs are placed at the centres of voxels of the instance drawn uniformly
/// without replacement, each a one-point `paint <class> <radius> x y z` stroke. The class of an
/// instance is the majority gt_label over its voxels (a voxel without gt_label votes 0; ties go to
/// the smaller id); instances of class 0 get no dabs, nor do voxels without an instance. The result
/// depends only on the scene and the parameters (not on the thread count or the platform).

#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbpaint {

struct SimulatedUserParams {
    int pointsPerDab = 200; ///< >= 1
    double radius = 0.05;   ///< dab radius, metres, > 0
    uint64_t seed = 1;      ///< seeds std::mt19937_64
};

/// @param instances if given, receives the number of instances that got dabs.
/// @throw InputError when the scene has no gt_instance or gt_label grid, a parameter is out of
/// range, or an instance's class is not in scene.classes.
std::vector<Stroke> simulateDabs(const Scene& scene, const SimulatedUserParams& params, size_t* instances = nullptr);

} // namespace vdbpaint
