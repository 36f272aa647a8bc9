#include "Commands.h"
#include "Progress.h"
#include "Steps.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/fusion/LabelImageFusion.h"
#include "vdbpaint/fusion/SequenceFusion.h"
#include "vdbpaint/scene/ClassTable.h"
#include "vdbpaint/track/TrackedFusion.h"
#include "vdbpaint/track/Trajectory.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace vdbpaint::cli {

namespace {

FusionParams fusionParams(const FuseArgs& args)
{
    FusionParams params;
    params.minDepth = args.minDepth;
    params.maxDepth = args.maxDepth;
    params.maxWeight = args.maxWeight;
    params.integrateColor = !args.noColor;
    params.carveFreeSpace = args.carve;
    return params;
}

/// The sequence's classes.txt (as `vdbpaint sample` writes it), if there is one.
void readSequenceClasses(const std::filesystem::path& dir, Scene& scene)
{
    const std::filesystem::path file = dir / "classes.txt";
    if (!std::filesystem::exists(file)) return;
    scene.classes = ClassTable::read(file);
    spdlog::info("{}: {} classes stored in the scene", file.string(), scene.classes.size());
}

/// A new scene of --voxel and --trunc, or the scene --into continues (its voxel size, truncation,
/// transform, labels and every other grid kept).
Scene startingScene(const FuseArgs& args)
{
    if (!args.into.empty()) {
        Scene scene = Scene::load(args.into);
        spdlog::info("{}: continuing its {} active voxels ({} m voxels, {} m truncation)", args.into,
                     scene.activeVoxelCount(), scene.voxelSize(), scene.truncation());
        return scene;
    }
    const double trunc = args.trunc > 0 ? args.trunc : 4.0 * args.voxel;
    if (trunc < args.voxel)
        throw InputError(fmt::format("--trunc {} m is less than one voxel ({} m): the band would have holes", trunc, args.voxel));
    return Scene(args.voxel, trunc);
}

/// Fuses at the sequence's own poses (fusion/SequenceFusion.h), keeping the poses of the fused frames.
FusionOutcome fuseAtSequencePoses(const FuseArgs& args, const SequenceReader& sequence, const FrameRange& range,
                                  TsdfIntegrator& integrator, const FrameObserver& observe, const StepProgress& progress)
{
    FusionOutcome outcome;
    const std::vector<size_t> indices = range.indices(sequence.size());
    std::optional<Pose> pending; // the pose of the frame being integrated
    ProgressBar bar("fusing", progress);
    const auto report = fuseSequence(
        sequence, range, integrator, args.tracking.strict,
        [&](size_t done, size_t total, double ms) {
            if (ms >= 0 && pending) outcome.trajectory.push_back({trajectoryTime(sequence, indices[done - 1]), *pending});
            pending.reset();
            bar.update(done, total, ms >= 0 ? fmt::format("{:.1f} ms/frame", ms) : "skipped");
        },
        [&](const RgbdFrame& frame) {
            if (observe) observe(frame);
            pending = frame.cameraToWorld;
        });
    bar.finish();
    outcome.fused = report.fused;
    outcome.skipped = report.skipped.size();
    outcome.medianIntegrationMs = report.medianIntegrationMs();
    outcome.flushMs = report.flushMs;
    return outcome;
}

/// Fuses while tracking the camera (track/TrackedFusion.h).
FusionOutcome fuseTracking(const FuseArgs& args, const SequenceReader& sequence, const FrameRange& range,
                           const Scene& scene, TsdfIntegrator& integrator, const FrameObserver& observe,
                           const StepProgress& progress)
{
    ProgressBar bar("tracking", progress);
    const TrackedFusionReport report = fuseSequenceTracked(
        sequence, range, scene, integrator, args.tracking.params(args.minDepth, args.maxDepth), args.tracking.strict,
        [&](size_t done, size_t total, double ms) { bar.update(done, total, ms >= 0 ? fmt::format("{:.1f} ms/frame", ms) : "skipped"); },
        observe);
    bar.finish();
    const size_t damaged = report.skipped.size() - report.lost - report.withoutDepth;
    fmt::print("tracked {} frames: {} lost, {} without valid depth, {} damaged; median tracking {:.1f} ms/frame\n",
               report.fused, report.lost, report.withoutDepth, damaged, TrackedFusionReport::median(report.trackingMs));
    FusionOutcome outcome;
    outcome.fused = report.fused;
    outcome.skipped = report.skipped.size();
    outcome.medianIntegrationMs = TrackedFusionReport::median(report.integrationMs);
    outcome.flushMs = report.flushMs;
    outcome.trajectory = report.trajectory;
    return outcome;
}

void runFuse(const FuseArgs& args)
{
    std::unique_ptr<tbb::global_control> threads;
    if (args.threads > 0)
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, args.threads);
    checkOutputPath(args.output, {".vdb"}, {args.into});
    const std::string& posesOut = args.tracking.posesOut;
    if (posesOutIsFolder(posesOut)) {
        prepareOutputFolder(posesOut);
    } else if (!posesOut.empty()) {
        checkOutputPath(posesOut, {}, {args.into});
        checkDistinctOutputs({args.output, posesOut});
    }
    const Fused fused = fuseInput(args);
    const Scene& scene = fused.scene;
    const FusionOutcome& outcome = fused.outcome;
    scene.save(args.output);
    writePoses(posesOut, outcome.trajectory);
    const double mib = double(scene.memoryBytes()) / (1024.0 * 1024.0);
    const auto voxels = scene.activeVoxelCount();
    fmt::print("fused {} frames ({} skipped), {} active voxels, {:.1f} MiB ({:.1f} B/voxel), median integration "
               "{:.2f} ms/frame -> {}\n",
               outcome.fused, outcome.skipped, voxels, mib, voxels ? double(scene.memoryBytes()) / double(voxels) : 0.0,
               outcome.medianIntegrationMs, args.output);
}
} // namespace

Fused fuseInput(const FuseArgs& args, const StepProgress& progress)
{
    const FrameRange range = parseFrameRange(args.seq.frames);
    auto sequence = openSequence(args.seq.dir, args.seq.options());
    spdlog::info("{}: {} sequence, {} frames", args.seq.dir, sequence->format(), sequence->size());
    const bool track = tracksCamera(args.tracking.track, *sequence, args.seq.dir);
    if (track && !args.into.empty())
        throw InputError(fmt::format("{}: --into continues a scene at the sequence's own poses; tracking would start at the "
                                     "first frame's pose (the identity without poses), not where {} was last tracked: "
                                     "fuse the whole sequence in one run",
                                     args.seq.dir, args.into));

    Fused fused{startingScene(args), {}};
    Scene& scene = fused.scene;
    { // the integrator and the label fusion refer to the scene: done with it before it is returned
        TsdfIntegrator integrator(scene, fusionParams(args));
        std::optional<LabelImageFusion> labels;
        FrameObserver observe;
        if (args.labels) {
            readSequenceClasses(args.seq.dir, scene);
            labels.emplace(scene);
            observe = [&](const RgbdFrame& frame) { labels->addFrame(frame); };
        }
        fused.outcome = track ? fuseTracking(args, *sequence, range, scene, integrator, observe, progress)
                              : fuseAtSequencePoses(args, *sequence, range, integrator, observe, progress);
        spdlog::info("weights and colours written to the scene's grids in {:.0f} ms", fused.outcome.flushMs);
        if (fused.outcome.fused == 0) throw InputError(fmt::format("{}: no frame could be fused", args.seq.dir));
        if (scene.activeVoxelCount() == 0)
            throw InputError(fmt::format("{}: no voxel was observed: no depth lies within --min-depth {} and --max-depth {} m",
                                         args.seq.dir, args.minDepth, args.maxDepth));
        if (labels) {
            labels->writeTo(scene);
            spdlog::info("ground truth from {} labelled pixels: {} gt_label voxels, {} gt_instance voxels", labels->voteCount(),
                         scene.gtLabel->activeVoxelCount(), scene.gtInstance->activeVoxelCount());
        }
    }
    return fused;
}

void addFuseCommand(CLI::App& app)
{
    auto args = std::make_shared<FuseArgs>();
    CLI::App* cmd = app.add_subcommand("fuse", "Fuse an RGB-D sequence into a TSDF volume (scene.vdb)");
    args->seq.add(*cmd);
    cmd->add_option("-o,--output", args->output, "Output scene volume (.vdb)")->required();
    CLI::Option* voxel = cmd->add_option("--voxel", args->voxel, "Voxel size, metres")
                             ->check(between(kMinVoxelSize, kMaxVoxelSize))
                             ->capture_default_str();
    CLI::Option* trunc =
        cmd->add_option("--trunc", args->trunc, "Truncation distance, metres, at least one voxel (default: 4 voxels)")->check(positive());
    cmd->add_option("--min-depth", args->minDepth, "Ignore depth nearer than this, metres")->check(nonNegative())->capture_default_str();
    cmd->add_option("--max-depth", args->maxDepth, "Ignore depth farther than this, metres")->check(positive())->capture_default_str();
    cmd->add_option("--max-weight", args->maxWeight, "Cap of the accumulated weight per voxel (1-255)")
        ->check(between(1.0, 255.0))
        ->capture_default_str();
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    cmd->add_flag("--no-color", args->noColor, "Do not fuse colour");
    cmd->add_flag("--carve", args->carve,
                  "Also update free space more than one truncation in front of the surface (within band leaves)");
    cmd->add_flag("--labels", args->labels,
                  "Also fuse the ground-truth label images beside each depth image (frame-NNNNNN.label.png and "
                  ".instance.png, as 'vdbpaint sample' writes) into gt_label and gt_instance, for eval and "
                  "simulate-strokes; the folder's classes.txt becomes the scene's class table");
    cmd->add_option("--into", args->into,
                    "Continue this scene (.vdb, e.g. an earlier fuse or a level-set import): the frames are fused "
                    "into its grids, with its voxel size, truncation and transform; its labels are kept")
        ->check(CLI::ExistingFile)
        ->excludes(voxel)
        ->excludes(trunc)
        ->excludes("--labels");
    args->tracking.add(*cmd, "exit non-zero, write nothing", "");
    cmd->callback([args] { runFuse(*args); });
}

} // namespace vdbpaint::cli
