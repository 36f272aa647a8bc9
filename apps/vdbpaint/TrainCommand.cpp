#include "Commands.h"
#include "../common/CliChecks.h"
#include "Progress.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/learn/ForestFile.h"
#include "vdbpaint/learn/Training.h"

#include <fmt/format.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <map>
#include <optional>

namespace vdbpaint::cli {

/// --up x,y,z: parsed, or nullopt (estimate it).
std::optional<Eigen::Vector3f> upOption(const std::string& text)
{
    if (text.empty()) return std::nullopt;
    return parseUpVector(text);
}

void addTrainCommand(CLI::App& app)
{
    struct Args {
        std::vector<std::string> inputs;
        std::string output, up;
        TrainingParams params;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "train", "Train a streaming random forest on the labels of one or more labelled volumes (VOP, normal angle, height and geometric context features)");
    cmd->add_option("SCENES", args->inputs, "Labelled volumes (from label or predict); their 'label' grids are sampled")->required();
    cmd->add_option("-o,--output", args->output, "Forest file to write")->required();
    cmd->add_option("--trees", args->params.forest.trees, "Number of trees")->check(CLI::Range(1, 256))->capture_default_str();
    cmd->add_option("--seed", args->params.forest.seed, "Seed of every random choice (runs are deterministic per seed)")->capture_default_str();
    cmd->add_option("--up", args->up, "World up vector x,y,z (default: estimated from the normals and the floor)");
    cmd->add_option("--epochs", args->params.epochs, "Forest updates; each draws --per-class voxels of every class")
        ->check(positive())
        ->capture_default_str();
    cmd->add_option("--per-class", args->params.perClass, "Voxels per class per volume per epoch (the paper: 1000)")
        ->check(positive())
        ->capture_default_str();
    cmd->add_option("--depth", args->params.forest.maxDepth, "Maximum tree depth")->check(CLI::Range(0, 64))->capture_default_str();
    cmd->add_option("--reservoir", args->params.forest.reservoirSize, "Samples kept per leaf (K)")->check(positive())->capture_default_str();
    cmd->add_option("--splits", args->params.forest.maxSplitsPerUpdate, "Leaves split per tree per epoch at most (the paper: 4 per update of a live session, which makes thousands)")
        ->check(CLI::Range(1, 1024))
        ->capture_default_str();
    cmd->add_option("--patch", args->params.features.patchSize, "Voxel-oriented patch: pixels along a side (odd)")
        ->check(CLI::Range(3, 31))
        ->capture_default_str();
    cmd->add_option("--pixel", args->params.features.pixelSize, "Voxel-oriented patch: pixel size, metres")
        ->check(positive())
        ->capture_default_str();
    cmd->add_flag("!--no-context", args->params.features.geometricContext,
                  "Leave out the geometric context (local shape around the voxel, distance to the room's outline): "
                  "the paper's patch, normal angle and height only");
    const std::map<std::string, TrainingSource> sources{
        {"labels", TrainingSource::Labels}, {"user", TrainingSource::User}, {"confident", TrainingSource::Confident}};
    cmd->add_option("--train-on", args->params.source,
                    "Voxels to learn from: labels (strokes and propagation), user (strokes only), confident (strokes and propagated voxels "
                    "whose Q is at least --min-confidence)")
        ->transform(CLI::CheckedTransformer(sources, CLI::ignore_case))
        ->capture_default_str();
    cmd->add_option("--min-confidence", args->params.minConfidence, "With --train-on confident: the least Q of a propagated voxel, 0..1")
        ->check(between(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--context-blocks", args->params.features.contextBlocks,
                    "Geometric context: sizes of the shape blocks around a voxel, in 8^3-voxel leaves, odd, comma-separated (1,3,5: "
                    "16, 48 and 80 cm around, better on ScanNet rooms; 1: 16 cm only, better on the synthetic room; docs/learning.md)")
        ->delimiter(',')
        ->capture_default_str();
    cmd->callback([args] {
        checkOutputPath(args->output, {".forest"}, {args->inputs.begin(), args->inputs.end()});
        std::vector<Scene> scenes;
        std::vector<SceneFrame> frames;
        for (const std::string& file : args->inputs) {
            scenes.push_back(Scene::load(file));
            try {
                requireTrainingGrids(scenes.back(), args->params);
            } catch (const InputError& e) {
                throw InputError(fmt::format("{}: {}", file, e.what()));
            }
            frames.push_back(estimateSceneFrame(scenes.back(), upOption(args->up)));
            const SceneFrame& f = frames.back();
            spdlog::info("{}: up ({:.2f}, {:.2f}, {:.2f}) {}, floor at {:.3f} m", file, f.up.x(), f.up.y(), f.up.z(),
                         f.upEstimated ? "estimated" : "given", f.floorHeight);
        }
        std::vector<const Scene*> pointers;
        for (const Scene& s : scenes) pointers.push_back(&s);
        ProgressBar bar("training");
        TrainingReport report;
        const auto start = std::chrono::steady_clock::now();
        const StreamingForest forest = trainForest(pointers, frames, args->params, &report, [&](int epoch, int epochs) {
            bar.update(size_t(epoch), size_t(epochs));
        });
        bar.finish();
        saveForest(forest, args->output);
        const double seconds = secondsSince(start);
        fmt::print("trained {} trees on {} samples of {} classes in {:.1f} s: {} nodes, depth {}, {:.2f} ms per 5000 samples per tree; "
                   "wrote {}\n",
                   forest.params().trees, report.samples, report.classes, seconds, forest.nodeCount(), forest.depth(),
                   report.msPer5000PerTree(forest.params().trees), args->output);
    });
}

} // namespace vdbpaint::cli
