#pragma once
/// @file PointMaps.h
/// @brief Internal: the depth pyramid of a frame as camera-space point and normal maps, the
/// input of the ICP in PointToPlaneIcp.h. Not part of the public API.

#include "vdbpaint/core/Camera.h"

#include <opencv2/core.hpp>

#include <limits>
#include <vector>

namespace vdbpaint::internal {

/// Marks a pixel without a point, normal or intensity.
inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// One pyramid level: points and normals in the camera's frame, pixel for pixel.
struct PointLevel {
    Intrinsics intrinsics; ///< of this level's image size
    cv::Mat points;        ///< CV_32FC3 metres; x = NaN where there is no valid depth
    cv::Mat normals;       ///< CV_32FC3 unit normals facing the camera; x = NaN where none
};

/// Depth difference within a 2x2 block still averaged when halving, metres.
constexpr float kHalvingMaxDifference = 0.05f;

/// Depth in [@a minDepth, @a maxDepth] (metres), 0 elsewhere.
cv::Mat clipDepth(const cv::Mat& depth, float minDepth, float maxDepth);

/// Half the resolution: each 2x2 block averages its valid depths that lie within
/// @a maxDifference (metres) of the block's nearest, so depth edges are not blurred.
cv::Mat halveDepth(const cv::Mat& depth, float maxDifference);

/// The intrinsics of an image halved by halveDepth (pixel centres kept consistent).
Intrinsics halveIntrinsics(const Intrinsics& intrinsics);

/// Back-projects a depth image (0 = invalid) into camera-space points.
cv::Mat backProject(const cv::Mat& depth, const Intrinsics& intrinsics);

/// The largest depth step between the neighbours of a normal, as a fraction of its depth, at
/// pyramid level @a level (neighbours twice as far apart at each level).
float normalJumpFraction(int level);

/// Normals from central differences of @a points; none where a neighbour is missing or the
/// neighbours' depths differ by more than @a maxJumpFraction times the pixel's depth.
cv::Mat pointNormals(const cv::Mat& points, float maxJumpFraction);

/// @a levels levels of @a depth (already clipped): level 0 at full resolution, each next one halved.
std::vector<PointLevel> pointPyramid(const cv::Mat& depth, const Intrinsics& intrinsics, int levels);

/// Number of pixels of @a depth with a value in (0, inf).
size_t validDepthCount(const cv::Mat& depth);

} // namespace vdbpaint::internal
