#pragma once
/// @file ImageFile.h
/// @brief Writing an image file atomically: encoded in memory, then written to a temporary beside
/// the target and renamed over it, so an interrupted run leaves the previous file intact.

#include <opencv2/core.hpp>

#include <filesystem>

namespace vdbpaint {

/// Writes @a image (channels in OpenCV's order: BGR) encoded as the extension of @a file says
/// (.png, .jpg, ...). @throw InputError naming the file when it cannot be encoded or written.
void writeImageFile(const std::filesystem::path& file, const cv::Mat& image);

} // namespace vdbpaint
