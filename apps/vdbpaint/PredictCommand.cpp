#include "Commands.h"
#include "../common/CliChecks.h"
#include "Progress.h"
#include "Steps.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/learn/ForestFile.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/PredictionSmoothing.h"
#include "vdbpaint/scene/LabelSource.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <optional>
#include <sstream>

namespace vdbpaint::cli {

std::optional<Eigen::Vector3f> upOption(const std::string& text); // TrainCommand.cpp

namespace {

/// Gives @a scene the classes @a forest was trained with when it has none (a scan imported
/// without --classes); adds those it lacks and warns where the two tables disagree otherwise.
void adoptModelClasses(Scene& scene, const StreamingForest& forest, const std::string& sceneFile, const std::string& modelFile)
{
    if (forest.classTableText().empty()) {
        if (scene.classes.size() < 2)
            throw InputError(fmt::format("{}: the scene has no classes and {} records none (saved by an older vdbpaint); give --classes FILE",
                                         sceneFile, modelFile));
        return;
    }
    std::istringstream text(forest.classTableText());
    const ClassTable model = ClassTable::parse(text, modelFile + " (its class table)");
    if (scene.classes.size() < 2) {
        spdlog::info("{} has no classes: using the {} classes {} was trained with", sceneFile, model.size(), modelFile);
        scene.classes = model;
        return;
    }
    const std::vector<std::string> conflicts = mergeMissingClasses(scene.classes, model, modelFile);
    if (!conflicts.empty())
        spdlog::warn("{}: its classes disagree with those {} was trained with ({}); predicted ids follow the model", sceneFile,
                     modelFile, fmt::join(conflicts, "; "));
}

/// The solver's settings: the prior goes into the forest's unaries instead (predictionUnaries); the
/// radius is the scene's default unless --radius was given.
MeanFieldParams solverParams(const PredictArgs& args, const PredictionDefaults& defaults)
{
    MeanFieldParams params = args.params;
    params.method = args.method == "reference" ? MeanFieldMethod::Reference : MeanFieldMethod::Fast;
    params.thetaGeodesic = 0.0;
    if (!args.radiusGiven) params.radius = defaults.radius;
    return params;
}

} // namespace

PredictReport predictScene(Scene& scene, const StreamingForest& forest, PredictArgs& args, const StepProgress& progress)
{
    if (!args.classes.empty()) scene.classes = ClassTable::read(args.classes);
    adoptModelClasses(scene, forest, args.input, args.model);
    const SceneFrame frame = estimateSceneFrame(scene, upOption(args.up));
    const VoxelOrientedPatch features(scene, frame, vopParamsFromLayout(forest.featureLayout()));
    PredictReport report;
    // Before forest_label is set: a volume without label_source is derived as it was.
    LabelSourceTracker provenance(scene);
    const openvdb::Int64Grid::Ptr predictions =
        predictBand(scene, features, forest, &report.forest, temperedPrior(forest.classPrior(), args.priorPower));
    scene.forestLabel = predictionLabels(*predictions, scene);
    const PredictionDefaults defaults = predictionDefaults(scene);
    MeanFieldSolver solver(scene, solverParams(args, defaults));
    blendPredictions(scene, *predictions, args.gamma);
    const float weight = args.unaryWeightGiven ? args.unaryWeight : defaults.unaryWeight;
    solver.addUnarySource(predictionUnaries(scene, predictions, weight, args.params.thetaGeodesic, args.params.geodesic));
    if (args.iterations > 0) {
        ProgressBar bar("mean-field", progress);
        report.meanField = solveToConvergence(solver, args.iterations, [&](int i, const MeanFieldStepStats& step) {
            bar.update(size_t(i), size_t(args.iterations), fmt::format("{} labels changed", step.changedLabels));
        });
        report.smoothed = true;
    }
    solver.writeLabels();
    // The forest's unaries took part in every unpainted voxel's solve.
    provenance.update(scene, LabelSource::Forest);
    return report;
}

void addPredictCommand(CLI::App& app)
{
    auto args = std::make_shared<PredictArgs>();
    CLI::App* cmd = app.add_subcommand("predict", "Label a volume with a trained forest (eq. 9 unaries), then smooth with mean-field "
                                                  "(writes forest_label, label, label_q, label_source)");
    cmd->add_option("SCENE", args->input, "Volume from fuse or import (user labels in it are kept)")->required();
    cmd->add_option("--model", args->model, "Forest file from vdbpaint train")->required();
    cmd->add_option("-o,--output", args->output, "Output volume")->required();
    cmd->add_option("--classes", args->classes, "Class table file; default: the scene's own, else the one the model was trained with");
    cmd->add_option("--up", args->up, "World up vector x,y,z (default: estimated from the normals and the floor)");
    cmd->add_option("--iterations", args->iterations, "At most this many mean-field iterations (0: forest only)")
        ->check(nonNegative())
        ->capture_default_str();
    cmd->add_option("--gamma", args->gamma, "Eq. (14): weight of the previous Q against the forest's prediction, 0..1")
        ->check(between(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--unary-weight", args->unaryWeight,
                    "Scale of the forest unaries -log P_F (eq. 9 has 1, the default on a painted scene; below 1 lets mean-field "
                    "outvote the forest's voxel-by-voxel errors)")
        ->check(positive())
        ->capture_default_str();
    cmd->add_option("--prior-power", args->priorPower,
                    "Multiply the forest's class-balanced P_F by the class shares of its training labels raised to this power (0: no prior, 1: the full shares)")
        ->check(between(0.0, 2.0))
        ->capture_default_str();
    addMeanFieldOptions(*cmd, args->params, args->method);
    addGeodesicOptions(*cmd, args->params);
    cmd->get_option("--radius")->description("Neighbourhood radius, metres (a painted scene: 0.06, as label, unless given)");
    cmd->callback([args, cmd] {
        args->radiusGiven = cmd->count("--radius") > 0;
        args->unaryWeightGiven = cmd->count("--unary-weight") > 0;
        checkOutputPath(args->output, {".vdb"}, {args->input, args->model, args->classes});
        Scene scene = Scene::load(args->input);
        const StreamingForest forest = loadForest(args->model);
        const PredictReport report = predictScene(scene, forest, *args);
        fmt::print("forest: {} voxels in {:.2f} s, {:.2f} M voxels per second (features included)\n", report.forest.voxels,
                   report.forest.seconds, report.forest.voxelsPerSecond() * 1e-6);
        if (report.smoothed)
            fmt::print("mean-field: {} after {} iterations, {:.1f} ms per iteration (median)\n",
                       report.meanField.converged ? "converged" : "stopped", report.meanField.iterations, report.meanField.msPerIteration);
        scene.save(args->output);
        fmt::print("wrote {} (forest_label, label, label_q, label_source)\n", args->output);
    });
}

} // namespace vdbpaint::cli
