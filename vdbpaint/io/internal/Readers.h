#pragma once
/// @file Readers.h
/// @brief Internal: the per-layout entry points of the format table and the helpers they share.
/// Not part of the public API; include SequenceReader.h instead.

#include "vdbpaint/io/SequenceReader.h"

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vdbpaint::internal {

namespace fs = std::filesystem;

/// File extensions (lower case, with the dot) the readers accept.
inline const std::vector<std::string_view> kDepthExtensions = {".png", ".exr"};
inline const std::vector<std::string_view> kColorExtensions = {".jpg", ".jpeg", ".png", ".ppm", ".bmp"};

/// The lower-cased extension of @a file, with the dot (".PNG" -> ".png").
std::string lowerExtension(const fs::path& file);

/// Regular files directly in @a dir whose extension is one of @a extensions, sorted by name.
/// Returns an empty list for a missing or unreadable folder (detection must not throw).
std::vector<fs::path> listFiles(const fs::path& dir, const std::vector<std::string_view>& extensions);

/// True when @a p is an existing regular file / folder; never throws.
bool isFile(const fs::path& p);
bool isFolder(const fs::path& p);

/// @a opts.depthScale when given, else the layout's @a layoutDefault (stored PNG value / scale = metres).
double depthScale(const SequenceOptions& opts, double layoutDefault);

/// Reads one frame's images and combines them with its camera.
/// @param depthFile  16-bit PNG or float EXR depth
/// @param colorFile  colour image registered to the depth; empty path = no colour
/// @param pngScale   stored PNG value / pngScale = metres
/// @param intrinsics focal lengths and principal point (pixels); width/height are taken from the depth
/// @param cameraToWorld pose of the frame, metres
/// @throw FrameError naming the file for an unreadable image or a colour/depth size mismatch.
RgbdFrame loadFrame(const fs::path& depthFile, const fs::path& colorFile, double pngScale,
                    Intrinsics intrinsics, const Pose& cameraToWorld);

// The format table's rows (defined in SevenScenesReader.cpp, RedwoodReader.cpp, TumReader.cpp).
bool detectSevenScenes(const fs::path& dir);
std::unique_ptr<SequenceReader> openSevenScenes(const fs::path& dir, const SequenceOptions& opts);
bool detectRedwood(const fs::path& dir);
std::unique_ptr<SequenceReader> openRedwood(const fs::path& dir, const SequenceOptions& opts);
bool detectTum(const fs::path& dir);
std::unique_ptr<SequenceReader> openTum(const fs::path& dir, const SequenceOptions& opts);

} // namespace vdbpaint::internal
