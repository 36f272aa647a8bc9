#include "Commands.h"
#include "../common/CliChecks.h"
#include "Progress.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/scene/LabelSource.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

namespace vdbpaint::cli {

/// The mean-field options shared by every command that runs the solver.
void addMeanFieldOptions(CLI::App& cmd, MeanFieldParams& p, std::string& method, const std::string& radiusOption)
{
    cmd.add_option("--solver", method, "fast (sampled neighbourhood) or reference (every neighbour within the radius)")
        ->check(CLI::IsMember({"fast", "reference"}))
        ->capture_default_str();
    cmd.add_option(radiusOption, p.radius, "Neighbourhood radius, metres")->check(positive())->capture_default_str();
    cmd.add_option("--theta-p", p.thetaP, "Weight of the position kernel (eq. 4)")->check(nonNegative())->capture_default_str();
    cmd.add_option("--theta-a", p.thetaA, "Weight of the colour kernel (eq. 4)")->check(nonNegative())->capture_default_str();
    cmd.add_option("--theta-n", p.thetaN, "Weight of the normal kernel (eq. 4)")->check(nonNegative())->capture_default_str();
    cmd.add_option("--sigma-p", p.sigmaP, "Width of the position kernel, metres")->check(positive())->capture_default_str();
    cmd.add_option("--sigma-a", p.sigmaA, "Width of the colour kernel, RGB units 0..1")->check(positive())->capture_default_str();
    cmd.add_option("--sigma-n", p.sigmaN, "Width of the normal kernel, unit-normal difference")->check(positive())->capture_default_str();
    cmd.add_option("--theta-bg", p.thetaBackground, "Cost of a non-background class where nothing is known (eq. 5)")
        ->check(nonNegative())
        ->capture_default_str();
    cmd.add_option("--theta-seg", p.thetaSegment,
                   "Weight of the segment-consistency term: voxels are pulled towards the classes their surface segment "
                   "holds (0: off; the segments are made with the --seg-* options when the volume has none)")
        ->check(nonNegative())
        ->capture_default_str();
    addSegmentationOptions(cmd, p.segmentation);
    cmd.add_option("--stencil", p.fastStencilSize, "Fast solver: neighbourhood offsets sampled (>= 6; the face neighbours and symmetric pairs, chosen to be as isotropic as the full neighbourhood)")
        ->check(CLI::Range(6, 100000))
        ->capture_default_str();
    cmd.add_option("--confidence", p.confidence, "Skip voxels at least this sure of their label (adaptive scheduling; > 1 disables)")
        ->check(nonNegative())
        ->capture_default_str();
}

void addGeodesicOptions(CLI::App& cmd, MeanFieldParams& p)
{
    p.thetaGeodesic = kGeodesicPriorWeight;
    cmd.add_option("--theta-geo", p.thetaGeodesic,
                   "Weight of the geodesic prior: each surface voxel leans to the class of the user label nearest to it "
                   "along the surface, where creases and colour edges cost (0: off)")
        ->check(nonNegative())
        ->capture_default_str();
    cmd.add_option("--geo-length", p.geodesic.lengthCost, "Geodesic prior: cost of a one-voxel step on a smooth, even surface")
        ->check(positive())
        ->capture_default_str();
    cmd.add_option("--geo-tolerance", p.geodesic.tolerance, "Geodesic prior: a step's crease angle (radians) plus colour difference up to this costs nothing (noise)")
        ->check(nonNegative())
        ->capture_default_str();
    cmd.add_option("--geo-colour", p.geodesic.colourWeight, "Geodesic prior: weight of the RGB difference (0..1 units) against the crease angle (radians)")
        ->check(nonNegative())
        ->capture_default_str();
    cmd.add_option("--geo-convex", p.geodesic.convexFactor, "Geodesic prior: scale of the angle on convex creases (1: no convexity cue)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    cmd.add_option("--geo-normal-radius", p.geodesic.normalRadius,
                   "Geodesic prior: normals are averaged over the surface voxels within this many voxels (0: each voxel's own sdf gradient)")
        ->check(CLI::Range(0, 4))
        ->capture_default_str();
}

namespace {
/// "converged after 12 iterations, ..." for one solve; for a replayed session (several), the
/// count, how many converged and the iterations in all, then the last.
std::string describeSolves(const std::vector<ConvergenceStats>& solves)
{
    const ConvergenceStats& last = solves.back();
    std::string text = fmt::format("{} after {} iterations, {:.1f} ms per iteration (median), {} labels changed in the last",
                                   last.converged ? "converged" : "stopped", last.iterations, last.msPerIteration,
                                   last.lastChangedLabels);
    if (solves.size() == 1) return text;
    int iterations = 0, converged = 0;
    for (const ConvergenceStats& s : solves) {
        iterations += s.iterations;
        converged += s.converged ? 1 : 0;
    }
    return fmt::format("{} solves ({} converged), {} iterations in all; the last {}", solves.size(), converged, iterations, text);
}
} // namespace

void addLabelCommand(CLI::App& app)
{
    struct Args {
        std::string input, output, classes, strokes, method = "fast";
        int iterations = 200;
        MeanFieldParams params;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "label", "Apply paint/erase/enclose strokes and propagate them with mean-field (writes user_label, label, label_q, label_source)");
    cmd->add_option("SCENE", args->input, "Scene volume from fuse or import")->required();
    cmd->add_option("--classes", args->classes, "Class table file (id name [r g b] per line); default: the scene's own");
    cmd->add_option("--strokes", args->strokes,
                    "Strokes file (paint/erase/enclose lines; solve lines run mean-field there) or a viewer's session log "
                    "(<volume>.session, replayed from the volume it opened: its drags, undo and redo)")
        ->required();
    cmd->add_option("-o,--output", args->output, "Output volume")->required();
    cmd->add_option("--iterations", args->iterations, "At most this many mean-field iterations")
        ->check(positive())
        ->capture_default_str();
    addMeanFieldOptions(*cmd, args->params, args->method);
    addGeodesicOptions(*cmd, args->params);
    cmd->callback([args] {
        checkOutputPath(args->output, {".vdb"}, {args->input, args->classes, args->strokes});
        Scene scene = Scene::load(args->input);
        LabelSourceTracker provenance(scene);
        if (!args->classes.empty()) scene.classes = ClassTable::read(args->classes);
        // A viewer's session log may add the classes it paints.
        StrokeLines lines = readStrokeLines(args->strokes, scene.classes);
        if (lines.classes.size() < 2)
            throw InputError(fmt::format("{}: the scene has no classes; give --classes FILE", args->input));
        if (!lines.error.empty()) throw InputError(lines.error);
        const std::vector<Stroke>& strokes = lines.strokes;
        args->params.method = args->method == "reference" ? MeanFieldMethod::Reference : MeanFieldMethod::Fast;
        MeanFieldSolver solver(scene, args->params);
        spdlog::info("{} strokes; {} band voxels, {} stencil offsets", strokes.size(), solver.bandVoxelCount(), solver.stencilSize());
        ProgressBar bar("mean-field");
        const ReplayStats stats = replayStrokes(scene, solver, strokes, args->iterations, [&](int i, const MeanFieldStepStats& s) {
            bar.update(size_t(i), size_t(args->iterations), fmt::format("{} labels changed", s.changedLabels));
        });
        bar.finish();
        solver.writeLabels();
        // What the strokes spread is propagated; labels they left alone keep their source.
        provenance.update(scene, LabelSource::Propagated);
        scene.save(args->output);
        spdlog::info("{} user-label voxels changed", stats.changedVoxels);
        fmt::print("{}; Q {:.1f} bytes per band voxel; wrote {}\n", describeSolves(stats.solves), solver.qBytesPerVoxel(), args->output);
    });
}

} // namespace vdbpaint::cli
