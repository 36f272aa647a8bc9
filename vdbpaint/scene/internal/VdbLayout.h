#pragma once
/// @file VdbLayout.h
/// @brief Checks the length fields of a VDB file against its size before OpenVDB reads it.
///
/// OpenVDB sizes a string (a name, a metadata value, a transform type) from the 32-bit length in
/// front of it and fills it before reading: one damaged length in a file of a few KB costs up to
/// 4 GB and seconds before the read fails. This walks the parts of the format made of such fields
/// (header, file metadata, each grid's descriptor, metadata and transform type) and refuses a
/// length that runs past the end of the file.

#include <filesystem>

namespace vdbpaint::internal {

/// @throw InputError "FILE: damaged VDB file (... at byte N)" when a length field runs past the
/// end. Files older than format version 222, or written without grid offsets, have their header
/// and file metadata checked only: their grids cannot be found without reading them.
void checkVdbLengths(const std::filesystem::path& file);

} // namespace vdbpaint::internal
