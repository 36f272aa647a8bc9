#pragma once
/// @file VdbLayout.h
/// @brief What OpenVDB 10's reader does not check: the length fields of a VDB file, and the size
/// of each Blosc or zip chunk against its buffer.
///
/// OpenVDB sizes a string (a name, a metadata value, a transform type) from the 32-bit length in
/// front of it and fills it before reading: one damaged length in a file of a few KB costs up to
/// 4 GB and seconds before the read fails. This walks the parts of the format made of such fields
/// (header, file metadata, each grid's descriptor, metadata and transform type) and refuses a
/// length that runs past the end of the file.
///
/// OpenVDB 10.0's io::bloscFromStream and io::unzipFromStream read an uncompressed chunk at the
/// length the file states and compare it with the buffer afterwards, so one damaged length
/// overflows the heap (found by FuzzSceneLoad; later OpenVDB releases compare first). VdbLayout.cpp
/// defines both functions, so the dynamic linker binds OpenVDB's own calls to them: the stated size
/// is compared with the buffer before anything is read or allocated, and a Blosc chunk is checked
/// with blosc_cbuffer_validate before it is decompressed. They throw openvdb::RuntimeError, as
/// OpenVDB's do, which readVdb reports as a damaged file.

#include <filesystem>

namespace vdbpaint::internal {

/// @throw InputError "FILE: damaged VDB file (... at byte N)" when a length field runs past the
/// end. Files older than format version 222, or written without grid offsets, have their header
/// and file metadata checked only: their grids cannot be found without reading them.
void checkVdbLengths(const std::filesystem::path& file);

} // namespace vdbpaint::internal
