#pragma once
/// @file Checksum.h
/// @brief FNV-1a, the 64-bit hash of the forest file's checksum and of batch's done-records.

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace vdbpaint {

/// The FNV-1a offset basis: the hash of no bytes.
constexpr uint64_t kFnv1aBasis = 0xcbf29ce484222325ull;

/// FNV-1a over @a n bytes, byte by byte, continuing from @a hash.
uint64_t fnv1a64(const void* bytes, size_t n, uint64_t hash = kFnv1aBasis);

/// fnv1a64 of the first @a bytes of @a file (all of it by default), read in 1 MiB pieces.
/// @throw InputError naming @a file when it cannot be read or is shorter than @a bytes.
uint64_t fileChecksum(const std::filesystem::path& file, uint64_t bytes = UINT64_MAX);

} // namespace vdbpaint
