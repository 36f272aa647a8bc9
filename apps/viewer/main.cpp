// vdbpaint-viewer: paint labels on a volume with a mouse brush, watch them propagate, train the
// forest and let it label the rest; or replay an RGB-D sequence and paint while it fuses.
#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "../common/CliChecks.h"
#include "../vdbpaint/SequenceArgs.h" // the options fuse and accuracy take
#include "../vdbpaint/TrackingArgs.h"  // and those of fuse's tracking

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>

using namespace vdbpaint;

namespace {

/// The command line as CLI11 fills it; toOptions() checks and converts it.
struct Args {
    viewer::ViewerOptions options;
    std::string scene, save, classes, events, replay, size = "1024x768", up;
    cli::SequenceArgs seq;
    cli::TrackingArgs tracking;
};

void describe(CLI::App& app)
{
    app.description("vdbpaint-viewer: paint semantic labels on a volume with a mouse brush; mean-field spreads them to object "
                    "boundaries (annotate), a forest learns the classes (train) and labels what nobody painted (predict).\n"
                    "Opens a volume from `vdbpaint fuse` or `vdbpaint import`, or replays an RGB-D sequence with --sequence, "
                    "fusing as it plays (tracking the camera when the sequence has no poses, or with --track). Press ? in the window "
                    "for the keys.");
    app.footer("Events file (--events), one a line, # comments; pixels are window pixels, (0,0) top-left:\n"
               "  class <id> | paint x y [x y ...] | erase x y [...] | lasso x y x y x y [...]\n"
               "  key <name> (e.g. space, n, bracketright, ctrl+z, shift+3) | type <text> | mode annotate|train|predict\n"
               "  radius <metres> | wait <ms> | screenshot <file.png> | camera <4x4 camera-to-world pose file>\n"
               "  step [n] | seek <k>|end (with --replay: n events on or back, the state after event k)\n"
               "Every edit on a volume is logged as it happens to <volume>.session; reopening the volume after a crash\n"
               "replays what was not saved.\n"
               "A scripted run prints the status lines at each screenshot, then the median frame time while painting and\n"
               "the stroke-to-propagation latency.\n"
               "Example: xvfb-run -a vdbpaint-viewer scene.vdb --events session.txt --save painted.vdb");
}

void addOptions(CLI::App& app, Args& a)
{
    viewer::ViewerOptions& o = a.options;
    app.add_option("SCENE", a.scene, "Volume to open (.vdb)");
    app.add_option("--classes", a.classes, "Class table file (id name [r g b] a line); default: the volume's own");
    app.add_option("--save", a.save, "Where Ctrl+S saves (default: the volume itself; with --sequence, <folder name>.vdb); "
                                     "with --events, the volume written when the script ends");
    app.add_option("--events", a.events, "Replay the user input of this file (format below), then exit; renders off-screen "
                                         "but still needs a display: use xvfb-run -a");
    app.add_option("--replay", a.replay, "Play this session log (<volume>.session) or strokes file back on the volume, event "
                                         "by event: space plays, Left/Right step, Home/End, < > speed, a click on the timeline seeks");
    app.add_option("--size", a.size, "Window size WxH, pixels")->capture_default_str();
    app.add_option("--fov", o.verticalFovDegrees, "Vertical field of view, degrees")->check(cli::between(5.0, 150.0))->capture_default_str();
    app.add_option("--autosave-minutes", o.autosaveMinutes, "Autosave unsaved strokes to <save>.autosave.vdb this often (0: never)")
        ->check(cli::nonNegative())
        ->capture_default_str();
    app.add_option("--up", a.up, "World up vector x,y,z for the forest's features (default: estimated)");
    app.add_option("--seed", o.session.forest.seed, "Seed of the forest and of its training samples")->capture_default_str();
    app.add_option("--trees", o.session.forest.trees, "Trees of the forest trained live")->check(CLI::Range(1, 64))->capture_default_str();
    a.seq.add(app, "--sequence");
    app.add_option("--voxel", o.voxel, "With --sequence: voxel size, metres")
        ->check(cli::between(kMinVoxelSize, kMaxVoxelSize))
        ->capture_default_str();
    app.add_option("--trunc", o.truncation, "With --sequence: truncation, metres (default: 4 voxels)")->check(cli::positive());
    app.add_option("--min-depth", o.fusion.minDepth, "With --sequence: nearest depth fused, metres")
        ->check(cli::nonNegative())
        ->capture_default_str();
    app.add_option("--max-depth", o.fusion.maxDepth, "With --sequence: farthest depth fused, metres")
        ->check(cli::positive())
        ->capture_default_str();
    a.tracking.add(app, "the replay stops there; the viewer exits non-zero when it closes",
                   " at each save (the frames fused so far)");
}

/// The replay's options (--sequence) from the parsed command line. @throw InputError
void toSequenceOptions(const Args& a, viewer::ViewerOptions& options)
{
    const cli::TrackingArgs& t = a.tracking;
    if (a.seq.dir.empty()) {
        if (t.track || t.strict || !t.posesOut.empty()) throw InputError("--track, --strict and --poses-out need --sequence");
        return;
    }
    options.sequence = a.seq.dir;
    options.sequenceOptions = a.seq.options();
    options.frames = a.seq.frames;
    options.track = t.track;
    options.strict = t.strict;
    options.tracking = t.params(options.fusion.minDepth, options.fusion.maxDepth);
    options.posesOut = t.posesOut;
    if (cli::posesOutIsFolder(t.posesOut)) prepareOutputFolder(t.posesOut);
    else if (!t.posesOut.empty()) {
        checkOutputKind(t.posesOut, {}, {a.classes, a.events});
        checkDistinctOutputs({a.save, t.posesOut});
    }
}

/// The viewer's options from the parsed command line. @throw InputError
viewer::ViewerOptions toOptions(const Args& a)
{
    if (a.scene.empty() == a.seq.dir.empty()) throw InputError("give a volume to open or --sequence DIR (one of them)");
    viewer::ViewerOptions options = a.options;
    char x = 0;
    if (std::sscanf(a.size.c_str(), "%d%c%d", &options.width, &x, &options.height) != 3 || x != 'x' || options.width < 64 ||
        options.height < 64 || options.width > 8192 || options.height > 8192)
        throw InputError(fmt::format("--size: expected WxH (64..8192), got '{}'", a.size));
    // Saving over the volume opened is what Ctrl+S does by default; over the class table or the
    // script, never. Its folder may still be made while the viewer runs: a failed save keeps the
    // strokes beside the volume.
    if (!a.save.empty()) checkOutputKind(a.save, {".vdb"}, {a.classes, a.events, a.replay});
    if (!a.replay.empty() && a.scene.empty()) throw InputError("--replay plays a session back on a volume: give the volume, not --sequence");
    options.scene = a.scene;
    options.replay = a.replay;
    options.save = a.save;
    options.classes = a.classes;
    if (!a.up.empty()) options.session.up = parseUpVector(a.up);
    toSequenceOptions(a, options);
    options.offscreen = !a.events.empty();
    return options;
}

void printStats(const viewer::ViewerStats& s)
{
    const double paintMs = viewer::ViewerStats::median(s.paintFrameMs);
    fmt::print("painting: {} frames, median {:.1f} ms/frame ({:.1f} fps); stroke to first propagation: median {:.1f} ms over {} "
               "strokes; full-resolution view: median {:.1f} ms\n",
               s.paintFrameMs.size(), paintMs, paintMs > 0 ? 1e3 / paintMs : 0.0, viewer::ViewerStats::median(s.latencyMs), s.latencyMs.size(),
               viewer::ViewerStats::median(s.fullViewMs));
    if (s.playFrameMs.empty()) return;
    const double playMs = viewer::ViewerStats::median(s.playFrameMs);
    fmt::print("sequence: {} frames played, median {:.1f} ms/frame ({:.1f} fps)\n", s.playFrameMs.size(), playMs, playMs > 0 ? 1e3 / playMs : 0.0);
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app;
    describe(app);
    Args args;
    addOptions(app, args);
    spdlog::set_default_logger(spdlog::stderr_color_mt("vdbpaint-viewer"));
    spdlog::set_pattern("%^%l%$: %v");
    try {
        app.parse(argc, argv);
        const viewer::ViewerOptions options = toOptions(args);
        // The script is read before the window opens: a bad line costs nothing.
        const std::vector<ScriptEvent> script = args.events.empty() ? std::vector<ScriptEvent>{} : readEventScript(args.events);
        viewer::Viewer view(options);
        if (args.events.empty()) return view.runInteractive();
        const int rc = view.runScript(script);
        printStats(view.stats());
        return rc;
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 1;
    } catch (const InputError& e) {
        std::fprintf(stderr, "vdbpaint-viewer: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vdbpaint-viewer: internal error: %s\n", e.what());
        return 2;
    }
}
