#pragma once
/// @file OutputPath.h
/// @brief Checking an output path before any work is done, so a run never ends, after minutes
/// of work, in "cannot write", and never writes over one of its own inputs.

#include <filesystem>
#include <string>
#include <vector>

namespace vdbpaint {

/// The extensions of the project's binary formats, which a text output must not carry (a strokes
/// file written over "scene.vdb" would destroy a painted volume).
const std::vector<std::string>& binaryExtensions();

/// Checks that @a output can be written and is safe to write: it is not a folder, its folder
/// exists and is writable, its extension (case-insensitive, with the dot) is one of
/// @a extensions (empty: a text file, any extension but binaryExtensions()), and it is none of
/// @a inputs (same path or same file through a link).
/// @throw InputError naming @a output and the problem.
void checkOutputPath(const std::filesystem::path& output, const std::vector<std::string>& extensions,
                     const std::vector<std::filesystem::path>& inputs = {});

/// checkOutputPath's checks of the name alone (kind, none of @a inputs), for an output written
/// much later (the viewer's save), whose folder may be created meanwhile.
void checkOutputKind(const std::filesystem::path& output, const std::vector<std::string>& extensions,
                     const std::vector<std::filesystem::path>& inputs = {});

/// Creates folder @a dir (and its parents) when missing, for outputs written into it.
/// @throw InputError naming @a dir when it is a file, cannot be created or is not writable.
void prepareOutputFolder(const std::filesystem::path& dir);

/// @throw InputError when two of @a outputs are the same file (e.g. render's colour and labels images).
void checkDistinctOutputs(const std::vector<std::filesystem::path>& outputs);

} // namespace vdbpaint
