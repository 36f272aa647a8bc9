#pragma once
/// @file IntensityMaps.h
/// @brief Internal: the intensity pyramid of a frame's colour for the photometric term of the
/// ICP (PointToPlaneIcp.h), pixel for pixel with the depth pyramid (PointMaps.h). Not part of
/// the public API.

#include <opencv2/core.hpp>

#include <vector>

namespace vdbpaint::internal {

/// One pyramid level: intensity in [0, 1] and its image gradient (per pixel, central differences;
/// 0 on the border row and column).
struct IntensityLevel {
    cv::Mat intensity; ///< CV_32FC1
    cv::Mat gradX;     ///< CV_32FC1, d intensity / d u
    cv::Mat gradY;     ///< CV_32FC1, d intensity / d v
};

/// The intensity (Rec. 601 luma) of @a rgb (CV_8UC3, RGB order), halved (2x2 averages, as
/// halveIntrinsics expects) until its width is at most @a width, then @a levels levels, each
/// next one halved again. Empty when @a rgb is not a CV_8UC3 image.
std::vector<IntensityLevel> intensityPyramid(const cv::Mat& rgb, int width, int levels);

/// @a levels levels of @a intensity (CV_32FC1, NaN where unknown), each next one halved; a
/// block with an unknown pixel, and a gradient with an unknown neighbour, are unknown.
std::vector<IntensityLevel> intensityPyramidOf(const cv::Mat& intensity, int levels);

/// The 8-bit intensity of a level (OpenCV's RGB-D odometry takes CV_8UC1).
cv::Mat intensityBytes(const IntensityLevel& level);

} // namespace vdbpaint::internal
