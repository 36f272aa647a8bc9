#pragma once
/// @file ImageHeader.h
/// @brief The pixel size an encoded PNG, JPEG or OpenEXR image declares in its header, read
/// before decoding: OpenCV allocates whatever a header declares (up to 2^30 pixels), so a
/// damaged header of a few bytes would otherwise cost gigabytes and seconds.

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace vdbpaint::internal {

/// Width and height from the header of @a bytes when they hold a PNG, JPEG or OpenEXR image;
/// nullopt for another format or a header too short to say.
std::optional<cv::Size> declaredImageSize(const std::vector<uchar>& bytes);

} // namespace vdbpaint::internal
