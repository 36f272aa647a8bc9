#pragma once
/// @file Commands.h
/// @brief The vdbpaint subcommands. Each adds itself to the CLI11 app; its callback throws
/// vdbpaint::InputError for bad input, which main() prints and turns into exit status 1.

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <CLI/CLI.hpp>
#include <string>

namespace vdbpaint::cli {

void addFuseCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addExportCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addSampleCommand(CLI::App& app);
void addAccuracyCommand(CLI::App& app);
void addImportCommand(CLI::App& app);
void addLabelCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addSimulateStrokesCommand(CLI::App& app);
void addSimulateSessionCommand(CLI::App& app);
void addTrainCommand(CLI::App& app);
void addPredictCommand(CLI::App& app);
void addSegmentCommand(CLI::App& app);
void addTrajectoryErrorCommand(CLI::App& app);
void addBatchCommand(CLI::App& app);

/// --solver (into @a method), --radius (named @a radiusOption where a command's --radius means
/// something else), --theta-*, --sigma-*, --theta-bg, --theta-seg, --seg-*, --confidence (defined
/// in LabelCommand.cpp; predict and simulate-session share them).
void addMeanFieldOptions(CLI::App& cmd, MeanFieldParams& params, std::string& method, const std::string& radiusOption = "--radius");
/// The weight label, predict and simulate-session give the geodesic prior unless told otherwise
/// (the library's default, 0, keeps it off in the viewer, which would remake it after every stroke).
constexpr double kGeodesicPriorWeight = 2.0;
/// --theta-geo (default kGeodesicPriorWeight) and --geo-length, --geo-tolerance, --geo-colour,
/// --geo-convex, --geo-normal-radius (defined in LabelCommand.cpp).
void addGeodesicOptions(CLI::App& cmd, MeanFieldParams& params);
/// --seg-threshold, --seg-colour, --seg-convex, --seg-min (defined in SegmentCommand.cpp).
void addSegmentationOptions(CLI::App& cmd, SegmentationParams& params);

} // namespace vdbpaint::cli
