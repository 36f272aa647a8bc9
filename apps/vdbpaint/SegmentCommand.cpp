#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <fmt/format.h>

#include <chrono>
#include <memory>

namespace vdbpaint::cli {

void addSegmentationOptions(CLI::App& cmd, SegmentationParams& p)
{
    cmd.add_option("--seg-threshold", p.threshold, "Segmentation: k of the merge predicate (larger: larger segments)")
        ->check(positive())
        ->capture_default_str();
    cmd.add_option("--seg-colour", p.colourWeight, "Segmentation: weight of the RGB difference (0..1 units) against the normal term")
        ->check(nonNegative())
        ->capture_default_str();
    cmd.add_option("--seg-convex", p.convexFactor, "Segmentation: scale of the normal term on convex creases (1: no convexity cue)")
        ->check(between(0.0, 1.0))
        ->capture_default_str();
    cmd.add_option("--seg-min", p.minVoxels, "Segmentation: smaller segments are merged into a neighbour, voxels")
        ->check(positive())
        ->capture_default_str();
}

void addSegmentCommand(CLI::App& app)
{
    struct Args {
        std::string input, output;
        SegmentationParams params;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("segment", "Over-segment the surface by normal and colour differences "
                                                  "(Felzenszwalb-Huttenlocher; writes the segment grid)");
    cmd->add_option("SCENE", args->input, "Scene volume from fuse or import")->required();
    cmd->add_option("-o,--output", args->output, "Output volume")->required();
    addSegmentationOptions(*cmd, args->params);
    cmd->callback([args] {
        checkOutputPath(args->output, {".vdb"}, {args->input});
        Scene scene = Scene::load(args->input);
        const auto start = std::chrono::steady_clock::now();
        SegmentationStats stats;
        scene.segment = segmentSurface(scene, args->params, &stats);
        const double seconds = secondsSince(start);
        scene.save(args->output);
        fmt::print("{} segments over {} surface voxels ({} edges) in {:.2f} s; wrote {}\n", stats.segments, stats.surfaceVoxels,
                   stats.edges, seconds, args->output);
    });
}

} // namespace vdbpaint::cli
