#pragma once
/// @file AtomicFile.h
/// @brief Writing an output so that an interrupted run leaves the previous file intact.

#include <filesystem>
#include <functional>
#include <ostream>

namespace vdbpaint {

/// The temporary name used beside @a file while it is written ("<stem>.tmp-<pid><ext>").
std::filesystem::path temporaryPathFor(const std::filesystem::path& file);

/// Calls @a write with a binary stream on a temporary file beside @a file, then renames it over
/// @a file. On any failure the temporary is removed and InputError naming @a file is thrown.
void writeFileAtomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write);

/// Renames a finished temporary @a tmp over @a file, or removes it and throws InputError.
void commitTemporary(const std::filesystem::path& tmp, const std::filesystem::path& file);

} // namespace vdbpaint
