#include "Commands.h"
#include "Progress.h"
#include "SequenceArgs.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/SequenceFusion.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <memory>

namespace vdbpaint::cli {

void addFuseCommand(CLI::App& app)
{
    struct Args {
        SequenceArgs seq;
        std::string output;
        double voxel = 0.006;
        double trunc = 0.0;
        double minDepth = 0.2, maxDepth = 4.0;
        float maxWeight = 128.0f;
        int threads = 0;
        bool strict = false;
        bool noColor = false;
        bool carve = false;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("fuse", "Fuse an RGB-D sequence into a TSDF volume (scene.vdb)");
    args->seq.add(*cmd);
    cmd->add_option("-o,--output", args->output, "Output scene volume (.vdb)")->required();
    cmd->add_option("--voxel", args->voxel, "Voxel size, metres")->capture_default_str();
    cmd->add_option("--trunc", args->trunc, "Truncation distance, metres (default: 4 voxels)");
    cmd->add_option("--min-depth", args->minDepth, "Ignore depth nearer than this, metres")->capture_default_str();
    cmd->add_option("--max-depth", args->maxDepth, "Ignore depth farther than this, metres")->capture_default_str();
    cmd->add_option("--max-weight", args->maxWeight, "Cap of the accumulated weight per voxel (1-255)")->capture_default_str();
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)");
    cmd->add_flag("--strict", args->strict, "Stop at the first damaged frame (exit non-zero, write nothing)");
    cmd->add_flag("--no-color", args->noColor, "Do not fuse colour");
    cmd->add_flag("--carve", args->carve,
                  "Also update free space more than one truncation in front of the surface (within band leaves)");
    cmd->callback([args] {
        std::unique_ptr<tbb::global_control> threads;
        if (args->threads > 0)
            threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, args->threads);
        const double trunc = args->trunc > 0 ? args->trunc : 4.0 * args->voxel;
        const FrameRange range = parseFrameRange(args->seq.frames);
        auto sequence = openSequence(args->seq.dir, args->seq.options());
        spdlog::info("{}: {} sequence, {} frames", args->seq.dir, sequence->format(), sequence->size());

        Scene scene(args->voxel, trunc);
        FusionParams params;
        params.minDepth = args->minDepth;
        params.maxDepth = args->maxDepth;
        params.maxWeight = args->maxWeight;
        params.integrateColor = !args->noColor;
        params.carveFreeSpace = args->carve;
        TsdfIntegrator integrator(scene, params);

        ProgressBar bar("fusing");
        const auto report = fuseSequence(*sequence, range, integrator, args->strict, [&](size_t done, size_t total, double ms) {
            bar.update(done, total, ms >= 0 ? fmt::format("{:.1f} ms/frame", ms) : "skipped");
        });
        bar.finish();
        spdlog::info("weights and colours written to the scene's grids in {:.0f} ms", report.flushMs);
        if (report.fused == 0) throw InputError(fmt::format("{}: no frame could be fused", args->seq.dir));
        scene.save(args->output);
        const double mib = double(scene.memoryBytes()) / (1024.0 * 1024.0);
        const auto voxels = scene.activeVoxelCount();
        fmt::print("fused {} frames ({} skipped), {} active voxels, {:.1f} MiB ({:.1f} B/voxel), median integration "
                   "{:.2f} ms/frame -> {}\n",
                   report.fused, report.skipped.size(), voxels, mib, voxels ? double(scene.memoryBytes()) / double(voxels) : 0.0,
                   report.medianIntegrationMs(), args->output);
    });
}

} // namespace vdbpaint::cli
