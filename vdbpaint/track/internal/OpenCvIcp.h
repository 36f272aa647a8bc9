#pragma once
/// @file OpenCvIcp.h
/// @brief Internal: the alignment of FrameTracker done by OpenCV contrib's cv::rgbd::ICPOdometry
/// (point-to-plane ICP on its own pyramids and normals), or with intensities its
/// cv::rgbd::RgbdICPOdometry (the same plus a photometric term), instead of alignPointToPlane,
/// kept to compare them (docs/performance.md, tracking). Not part of the public API.

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/track/internal/PointToPlaneIcp.h"

#include <opencv2/core.hpp>

namespace vdbpaint::internal {

struct OpenCvIcpSettings {
    IcpSettings icp;              ///< iterations per level and the correspondence distance
    float minDepth = 0.2f, maxDepth = 4.0f;
    double maxTranslation = 0.15; ///< metres: OpenCV fails a larger motion
    double maxRotationDegrees = 15.0;
};

/// Aligns @a frameDepth to @a modelDepth (CV_32FC1 metres, one camera) from @a initial; the
/// solution's inliers and residual are counted on the full-resolution pyramid levels
/// @a source and @a target as alignPointToPlane counts them. wellPosed is false when OpenCV
/// reports a failure. With @a frameGrey and @a referenceGrey (CV_8UC1, of the depth's size; the
/// reference seen from the model's camera), RgbdICPOdometry adds their photometric term.
IcpSolution alignWithOpenCv(const cv::Mat& frameDepth, const cv::Mat& modelDepth, const Intrinsics& camera,
                            const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                            const Eigen::Isometry3d& initial, const OpenCvIcpSettings& settings,
                            const cv::Mat& frameGrey = cv::Mat(), const cv::Mat& referenceGrey = cv::Mat());

} // namespace vdbpaint::internal
