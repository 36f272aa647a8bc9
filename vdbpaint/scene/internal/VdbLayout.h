#pragma once
/// @file VdbLayout.h
/// @brief What OpenVDB 10's reader does not check: the length fields of a VDB file, and the size
/// of each Blosc or zip chunk against its buffer.
///
/// OpenVDB sizes a string (a name, a metadata value, a transform type) from the 32-bit length in
/// front of it and fills it before reading: one damaged length in a file of a few KB costs up to
/// 4 GB and seconds before the read fails. readCheckedVdb reads a file as io::Stream does, grid
/// after grid, and before each part made of such fields (header, file metadata, each grid's
/// descriptor, metadata and transform type) checks them where the stream stands, refusing a length
/// that runs past the end of the file. Checking at the file's grid offsets instead missed a grid
/// whose offsets disagreed with where the stream stood (found by FuzzSceneLoad: a 900 MB string).
///
/// OpenVDB 10.0's io::bloscFromStream and io::unzipFromStream read an uncompressed chunk at the
/// length the file states and compare it with the buffer afterwards, so one damaged length
/// overflows the heap (found by FuzzSceneLoad; later OpenVDB releases compare first). VdbLayout.cpp
/// defines both functions, so the dynamic linker binds OpenVDB's own calls to them: the stated size
/// is compared with the buffer before anything is read or allocated, and a Blosc chunk is checked
/// with blosc_cbuffer_validate before it is decompressed. They throw openvdb::RuntimeError, as
/// OpenVDB's do, which readVdb reports as a damaged file.

#include <openvdb/openvdb.h>

#include <filesystem>
#include <istream>

namespace vdbpaint::internal {

/// The grids (and, if @a meta, the file metadata) of the VDB file @a file, open as @a in.
/// @throw InputError "FILE: damaged VDB file (... at byte N)" when a length field runs past the
/// end; OpenVDB's exceptions for other damage. Files older than format version 222 have their
/// header and file metadata checked only.
openvdb::GridPtrVecPtr readCheckedVdb(std::istream& in, const std::filesystem::path& file, openvdb::MetaMap::Ptr* meta);

} // namespace vdbpaint::internal
