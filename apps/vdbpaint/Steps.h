#pragma once
/// @file Steps.h
/// @brief The work of import, fuse, predict and export as functions on scenes in memory, so that
/// `batch` chains the same code the single commands run. Each command's callback checks its
/// outputs, calls its step, saves and prints; `batch` calls the steps one after the other.
/// Every step throws InputError for bad input.

#include "Commands.h"
#include "Progress.h"
#include "SequenceArgs.h"
#include "TrackingArgs.h"

#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/StreamingForest.h"
#include "vdbpaint/scene/Scene.h"

#include <string>
#include <vector>

namespace vdbpaint::cli {

/// `vdbpaint import`'s options.
struct ImportArgs {
    std::string scan;
    std::string output;
    std::string classes;
    std::string grid;
    std::string into;
    double voxel = 0.02;
    double trunc = 0.0;
    std::vector<double> viewpoint;
    int neighbours = 16;
    int threads = 0;
    std::vector<std::string> plyOnly; ///< the PLY options given on the command line
};

/// An imported scene, and what it was made of ("N points (T triangles)", "level set 'name'").
struct Imported {
    Scene scene;
    std::string what;
};

/// import's work: reads args.scan (PLY or VDB level set, by its extension) and args.classes.
Imported importInput(const ImportArgs& args);

/// `vdbpaint fuse`'s options.
struct FuseArgs {
    SequenceArgs seq;
    std::string output;
    std::string into;
    double voxel = 0.006;
    double trunc = 0.0;
    double minDepth = 0.2, maxDepth = 4.0;
    float maxWeight = 128.0f;
    int threads = 0;
    bool noColor = false;
    bool carve = false;
    bool labels = false;
    TrackingArgs tracking;
};

/// What either way of fusing gives the summary and --poses-out.
struct FusionOutcome {
    size_t fused = 0;
    size_t skipped = 0;
    double medianIntegrationMs = 0.0;
    double flushMs = 0.0;
    Trajectory trajectory; ///< the fused frames' poses
};

struct Fused {
    Scene scene;
    FusionOutcome outcome;
};

/// fuse's work: opens args.seq, fuses it (tracking the camera where fuse would), with the label
/// images under --labels. @a progress receives the frames' progress (a bar of its own without).
Fused fuseInput(const FuseArgs& args, const StepProgress& progress = {});

/// `vdbpaint predict`'s options.
struct PredictArgs {
    std::string input, output, model, classes, up, method = "fast";
    int iterations = 200;
    float gamma = 0.5f, unaryWeight = kPredictionUnaryWeight;
    float priorPower = kPriorPower;
    /// The radius and unary weight are predictionDefaults(scene)'s (learn/PredictionSmoothing.h)
    /// unless the options were given (the *Given flags); the geodesic prior applies to a painted scene.
    MeanFieldParams params = predictionSmoothingParams();
    bool radiusGiven = false, unaryWeightGiven = false;
    PredictArgs() { params.thetaGeodesic = kGeodesicPriorWeight; }
};

struct PredictReport {
    ForestPredictionStats forest;
    ConvergenceStats meanField;
    bool smoothed = false; ///< mean-field ran (iterations > 0)
};

/// predict's work on @a scene (args.input names it in messages): --classes, the model's classes,
/// forest_label, then mean-field; writes label and label_q. @a progress receives mean-field's.
PredictReport predictScene(Scene& scene, const StreamingForest& forest, PredictArgs& args, const StepProgress& progress = {});

/// `vdbpaint export`'s options.
struct ExportArgs {
    std::string input, vdb, mesh, meshPerClass, compression = "blosc", meshColor = "surface";
};

/// Checks export's outputs (before any work) against args.input.
void checkExportOutputs(const ExportArgs& args);

/// export's work on @a scene (args.input names it in messages): writes the outputs args names,
/// atomically. Returns one "wrote ..." line per output.
std::vector<std::string> exportScene(const Scene& scene, const ExportArgs& args);

} // namespace vdbpaint::cli
