#pragma once
/// @file Manifest.h
/// @brief The batch manifest: a tab-separated list of scans to label.
///
/// The first line that is not blank or a `#` comment is the header; it names the columns, in any
/// order: `id` and `input` (required), `output`, `classes`, `voxel` (optional). Each further line
/// is one scan:
/// - id: the scan's name, letters, digits, `.`, `_` and `-`; unique.
/// - input: a PLY scan (.ply), a vdbpaint volume (.vdb) or an RGB-D sequence folder.
/// - output: the scan's folder under the batch's output folder (default: the id).
/// - classes: a class table file for the import (PLY) or the fusion (sequence).
/// - voxel: the voxel size in metres of the import or fusion (default: the command's).
/// Relative paths are taken against the manifest's folder; an empty cell or `-` is no value.
/// A bad row (missing file, duplicate id, bad voxel...) keeps its place with its error, so the
/// other rows still run and `--row N` numbers stay those of the file.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace vdbpaint {

enum class ScanKind { PlyScan, Volume, Sequence };

/// One scan of the manifest.
struct ManifestRow {
    size_t line = 0;               ///< 1-based line in the manifest
    std::string id;
    std::filesystem::path input;   ///< resolved against the manifest's folder
    ScanKind kind = ScanKind::PlyScan;
    std::string output;            ///< folder under the output folder
    std::filesystem::path classes; ///< empty: none
    double voxel = 0.0;            ///< 0: the command's default
    std::string error;             ///< not empty: the row is bad ("manifest.tsv:4: ...") and is not run
};

struct Manifest {
    std::filesystem::path file;
    std::vector<ManifestRow> rows; ///< every data row in file order, bad ones included
    /// The errors of the bad rows, one per line, in file order.
    std::vector<std::string> errors() const;
};

/// Reads and checks @a file. @throw InputError naming the file (and line) when it cannot be read,
/// has no header, a header without id or input, an unknown column, or no row at all.
Manifest readManifest(const std::filesystem::path& file);

} // namespace vdbpaint
