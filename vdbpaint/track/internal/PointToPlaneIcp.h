#pragma once
/// @file PointToPlaneIcp.h
/// @brief Internal: coarse-to-fine point-to-plane ICP with projective data association, as in
/// KinectFusion. Not part of the public API.
///
/// Each source point, moved by the current estimate, is projected into the target's image at the
/// same level; the target point and normal at that pixel are its correspondence when they lie
/// within a distance and the normals within an angle. The Gauss-Newton step minimises the sum of
/// Huber-weighted squared distances along the target normals, linearised at the estimate; with
/// intensities, plus photometricWeight times the Huber-weighted squared intensity differences
/// between each source pixel and the reference image where its point projects (the reference
/// is the image of the camera the target view is seen from; a point is compared only where the
/// target's depth there shows it unoccluded), all in the same 6-DoF step. Rows
/// are reduced in parallel (TBB) into one partial sum each, added in row order: the result does
/// not depend on the thread count.

#include "vdbpaint/track/internal/IntensityMaps.h"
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
    /// Of a squared intensity difference (intensities in [0, 1]) against a squared distance
    /// (metres); 0: no photometric term.
    float photometricWeight = 0.0f;
    float intensityHuberDelta = 0.1f;         ///< larger intensity differences are weighted down
    float maxOcclusionDepth = 0.03f;          ///< metres: a point farther than this from the target's depth is hidden
};

/// The intensity pyramids of the source frame and of the reference (the target's camera), of
/// the sizes of the point pyramids.
struct IntensityPair {
    const std::vector<IntensityLevel>& source;
    const std::vector<IntensityLevel>& reference;
};

struct IcpSolution {
    Eigen::Isometry3d sourceToTarget = Eigen::Isometry3d::Identity();
    size_t inliers = 0;     ///< correspondences at full resolution in the last iteration
    size_t sourcePoints = 0; ///< source points with a normal at full resolution
    double rmse = 0.0;      ///< RMS point-to-plane distance of those correspondences, metres
    int iterations = 0;     ///< Gauss-Newton steps taken over all levels
    bool wellPosed = true;  ///< false when a step's normal matrix was singular (e.g. one plane in view)
};

/// Aligns @a source to @a target (both pyramids of the same sizes), starting from @a initial;
/// with @a intensities and a photometricWeight, the photometric term joins the geometric one.
/// inliers and rmse count the geometric correspondences only.
IcpSolution alignPointToPlane(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& initial, const IcpSettings& settings,
                              const IntensityPair* intensities = nullptr);

/// The correspondences (inliers, residual, source points) of @a pose at full resolution, without a step.
IcpSolution evaluateAlignment(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& pose, const IcpSettings& settings);

} // namespace vdbpaint::internal
