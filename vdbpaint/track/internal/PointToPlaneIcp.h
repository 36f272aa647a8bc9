#pragma once
/// @file PointToPlaneIcp.h
/// @brief Internal: coarse-to-fine point-to-plane ICP with projective data association, as in
/// KinectFusion. Not part of the public API.
///
/// Each source point, moved by the current estimate, is projected into the target's image at the
/// same level; the target point and normal at that pixel are its correspondence when they lie
/// within a distance and the normals within an angle. The Gauss-Newton step minimises the sum of
/// Huber-weighted squared distances along the target normals, linearised at the estimate. Rows
/// are reduced in parallel (TBB) into one partial sum each, added in row order: the result does
/// not depend on the thread count.

#include "vdbpaint/track/internal/PointMaps.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

namespace vdbpaint::internal {

struct IcpSettings {
    std::vector<int> iterations = {4, 5, 10}; ///< per level, finest first; its size is the level count
    float maxDistance = 0.1f;                 ///< metres between a point and its correspondence
    float minNormalCos = 0.94f;               ///< cosine of the largest angle between their normals
    float huberDelta = 0.0025f;               ///< metres: larger residuals are weighted down
    double minEigenvalueRatio = 1e-6;         ///< smallest / largest eigenvalue of the normal matrix
};

struct IcpSolution {
    Eigen::Isometry3d sourceToTarget = Eigen::Isometry3d::Identity();
    size_t inliers = 0;     ///< correspondences at full resolution in the last iteration
    size_t sourcePoints = 0; ///< source points with a normal at full resolution
    double rmse = 0.0;      ///< RMS point-to-plane distance of those correspondences, metres
    int iterations = 0;     ///< Gauss-Newton steps taken over all levels
    bool wellPosed = true;  ///< false when a step's normal matrix was singular (e.g. one plane in view)
};

/// Aligns @a source to @a target (both pyramids of the same sizes), starting from @a initial.
IcpSolution alignPointToPlane(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& initial, const IcpSettings& settings);

/// The correspondences (inliers, residual, source points) of @a pose at full resolution, without a step.
IcpSolution evaluateAlignment(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& pose, const IcpSettings& settings);

} // namespace vdbpaint::internal
