#include "Commands.h"
#include "../common/CliChecks.h"
#include "Progress.h"
#include "SequenceArgs.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/eval/SurfaceAccuracy.h"
#include "vdbpaint/export/Surface.h"
#include "vdbpaint/fusion/SequenceFusion.h"

#include <fmt/format.h>

#include <memory>

namespace vdbpaint::cli {

void addAccuracyCommand(CLI::App& app)
{
    struct Args {
        SequenceArgs seq;
        std::string scene, grid = "surface";
        double minDepth = 0.2, maxDepth = 4.0;
        int stride = 1;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "accuracy", "Measure a fused scene against its depth: median |signed distance| at back-projected depth points");
    cmd->add_option("SCENE", args->scene, "Scene volume from fuse")->required();
    args->seq.add(*cmd);
    cmd->add_option("--grid", args->grid, "surface (re-distanced, as exported) or sdf (the raw projective TSDF)")
        ->check(CLI::IsMember({"surface", "sdf"}))
        ->capture_default_str();
    cmd->add_option("--min-depth", args->minDepth, "metres")->check(nonNegative())->capture_default_str();
    cmd->add_option("--max-depth", args->maxDepth, "metres")->check(positive())->capture_default_str();
    cmd->add_option("--stride", args->stride, "Use every Nth pixel in x and y")->check(CLI::Range(1, 4096))->capture_default_str();
    cmd->callback([args] {
        const Scene scene = Scene::load(args->scene);
        const openvdb::FloatGrid::Ptr grid = args->grid == "surface" ? redistancedSurface(scene) : scene.sdf;
        auto sequence = openSequence(args->seq.dir, args->seq.options());
        const auto frames = parseFrameRange(args->seq.frames).indices(sequence->size());
        // The surface's zero crossing is compared with the fused one it must keep.
        const openvdb::FloatGrid* reference = args->grid == "surface" ? scene.sdf.get() : nullptr;
        SurfaceAccuracyMeter meter(*grid, args->minDepth, args->maxDepth, args->stride, reference);
        ProgressBar bar("measuring");
        size_t done = 0;
        for (size_t i : frames) {
            try {
                meter.addFrame(sequence->read(i));
            } catch (const FrameError& e) {
                fmt::print(stderr, "skipping frame: {}\n", e.what());
            }
            bar.update(++done, frames.size());
        }
        bar.finish();
        const SurfaceAccuracy r = meter.result();
        fmt::print("grid {}: {} depth points, {:.1f}% in band, median |distance| {:.2f} mm, mean {:.2f} mm, {:.1f}% within 1 cm\n",
                   args->grid, r.points, 100.0 * r.inBandFraction(), 1000.0 * r.medianAbsDistance,
                   1000.0 * r.meanAbsDistance, 100.0 * r.withinOneCmFraction());
        if (reference)
            fmt::print("zero crossing: median {:.3f} mm from the sdf's ({} points moved onto it)\n",
                       1000.0 * r.medianCrossingShift, r.crossingPoints);
    });
}

} // namespace vdbpaint::cli
