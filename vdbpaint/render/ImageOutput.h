#pragma once
/// @file ImageOutput.h
/// @brief Writing rendered images atomically (temporary file + rename).

#include <opencv2/core.hpp>

#include <filesystem>

namespace vdbpaint {

/// Writes an RGB (CV_8UC3) or single-channel 8/16-bit image; the encoding follows the extension
/// (.png, .jpg, ...). @throw InputError naming the file on failure.
void writeImage(const std::filesystem::path& file, const cv::Mat& image);

/// Writes float depth in metres as a 32-bit OpenEXR (channel "Z"). @throw InputError on failure.
void writeDepth(const std::filesystem::path& file, const cv::Mat& depthMetres);

} // namespace vdbpaint
