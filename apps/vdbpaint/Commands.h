#pragma once
/// @file Commands.h
/// @brief The vdbpaint subcommands. Each adds itself to the CLI11 app; its callback throws
/// vdbpaint::InputError for bad input, which main() prints and turns into exit status 1.

#include <CLI/CLI.hpp>

namespace vdbpaint::cli {

void addFuseCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addExportCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addSampleCommand(CLI::App& app);
void addAccuracyCommand(CLI::App& app);

} // namespace vdbpaint::cli
