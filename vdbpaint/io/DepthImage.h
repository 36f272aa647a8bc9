#pragma once
/// @file DepthImage.h
/// @brief Reading depth and colour images in the encodings the readers accept.

#include <opencv2/core.hpp>

#include <filesystem>

namespace vdbpaint {

/// Reads a depth image into CV_32FC1 metres, 0 = invalid. Safe to call from several threads.
/// - 16-bit single-channel PNG (by OpenCV): metres = value / @a pngScale (1000 for millimetres,
///   5000 for TUM); 0 and 65535 (7-Scenes' "no reading") are invalid.
/// - OpenEXR (.exr, by extension): float metres as DCC renderers write depth passes, @a pngScale
///   unused. The channel is the first of: "Z"; a name ending in ".Z"; "depth" or a name ending
///   in "Depth"/".depth"; "R"; "Y". HALF and UINT channels are converted. Non-finite and <= 0
///   values are invalid. Only the data window is read (its size is the image size, at most 16384
///   pixels a side).
/// @param pngScale stored PNG value per metre, > 0
/// @throw FrameError whose message starts with the file's path and says what is wrong (missing,
///        damaged, 8-bit or multi-channel PNG, EXR without a depth channel).
cv::Mat readDepthImage(const std::filesystem::path& file, double pngScale);

/// Reads an 8-bit colour image (JPEG, PNG, PPM, ...) as CV_8UC3 in RGB order; grey images are
/// expanded and 16-bit ones reduced to 8 bits.
/// @throw FrameError whose message starts with the file's path when it is missing or damaged.
cv::Mat readColorImage(const std::filesystem::path& file);

/// Reads a per-pixel id image (class or instance ids, 0 = none), as `vdbpaint sample` writes
/// them: an 8- or 16-bit single-channel PNG, returned as CV_16UC1.
/// @throw FrameError whose message starts with the file's path when it is missing, damaged or
///        has several channels.
cv::Mat readLabelImage(const std::filesystem::path& file);

/// Writes a CV_32FC1 depth image (metres) as a ZIP-compressed (lossless) OpenEXR file with one
/// FLOAT channel "Z"; readDepthImage reads it back exactly (apart from invalid values -> 0).
/// @throw InputError naming the file for a wrong image type or when the file cannot be written.
void writeDepthExr(const std::filesystem::path& file, const cv::Mat& depthMetres);

} // namespace vdbpaint
