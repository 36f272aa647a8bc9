// vdbpaint-viewer: paint labels on a volume with a mouse brush, watch them propagate, train the
// forest and let it label the rest; or replay an RGB-D sequence and paint while it fuses.
#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "../vdbpaint/SequenceArgs.h" // the options fuse and accuracy take

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv)
{
    using namespace vdbpaint;
    CLI::App app{"vdbpaint-viewer: paint semantic labels on a volume with a mouse brush; mean-field spreads them to object "
                 "boundaries (annotate), a forest learns the classes (train) and labels what nobody painted (predict).\n"
                 "Opens a volume from `vdbpaint fuse` or `vdbpaint import`, or replays an RGB-D sequence with --sequence, "
                 "fusing as it plays. Press ? in the window for the keys."};
    app.footer("Events file (--events), one a line, # comments; pixels are window pixels, (0,0) top-left:\n"
               "  class <id> | paint x y [x y ...] | erase x y [...] | lasso x y x y x y [...]\n"
               "  key <name> (e.g. space, n, bracketright, ctrl+z, shift+3) | type <text> | mode annotate|train|predict\n"
               "  radius <metres> | wait <ms> | screenshot <file.png> | camera <4x4 camera-to-world pose file>\n"
               "A scripted run prints the median frame time while painting and the stroke-to-propagation latency.\n"
               "Example: xvfb-run -a vdbpaint-viewer scene.vdb --events session.txt --save painted.vdb");
    viewer::ViewerOptions options;
    std::string scene, save, classes, events, size = "1024x768", up;
    cli::SequenceArgs seq;
    app.add_option("SCENE", scene, "Volume to open (.vdb)");
    app.add_option("--classes", classes, "Class table file (id name [r g b] a line); default: the volume's own");
    app.add_option("--save", save, "Where Ctrl+S saves (default: the volume itself; with --sequence, <folder name>.vdb); "
                                   "with --events, the volume written when the script ends");
    app.add_option("--events", events, "Replay the user input of this file (format below), then exit; renders off-screen "
                                       "but still needs a display: use xvfb-run -a");
    app.add_option("--size", size, "Window size WxH, pixels")->capture_default_str();
    app.add_option("--fov", options.verticalFovDegrees, "Vertical field of view, degrees")->check(CLI::Range(5.0, 150.0))->capture_default_str();
    app.add_option("--autosave-minutes", options.autosaveMinutes, "Autosave unsaved strokes to <save>.autosave.vdb this often (0: never)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--up", up, "World up vector x,y,z for the forest's features (default: estimated)");
    app.add_option("--seed", options.session.forest.seed, "Seed of the forest and of its training samples")->capture_default_str();
    app.add_option("--trees", options.session.forest.trees, "Trees of the forest trained live")->check(CLI::Range(1, 64))->capture_default_str();
    seq.add(app, "--sequence");
    app.add_option("--voxel", options.voxel, "With --sequence: voxel size, metres")->capture_default_str();
    app.add_option("--trunc", options.truncation, "With --sequence: truncation, metres (default: 4 voxels)");
    app.add_option("--min-depth", options.fusion.minDepth, "With --sequence: nearest depth fused, metres")->capture_default_str();
    app.add_option("--max-depth", options.fusion.maxDepth, "With --sequence: farthest depth fused, metres")->capture_default_str();
    spdlog::set_default_logger(spdlog::stderr_color_mt("vdbpaint-viewer"));
    spdlog::set_pattern("%^%l%$: %v");
    try {
        app.parse(argc, argv);
        if (scene.empty() == seq.dir.empty()) throw InputError("give a volume to open or --sequence DIR (one of them)");
        int w = 0, h = 0;
        char x = 0;
        if (std::sscanf(size.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 64 || h < 64 || w > 8192 || h > 8192)
            throw InputError(fmt::format("--size: expected WxH (64..8192), got '{}'", size));
        options.width = w;
        options.height = h;
        options.scene = scene;
        options.save = save;
        options.classes = classes;
        if (!up.empty()) options.session.up = parseUpVector(up);
        options.sequence = seq.dir;
        if (!seq.dir.empty()) {
            options.sequenceOptions = seq.options();
            options.frames = seq.frames;
        }
        std::vector<ScriptEvent> script;
        if (!events.empty()) {
            script = readEventScript(events); // before the window opens: a bad line costs nothing
            options.offscreen = true;
        }
        viewer::Viewer view(options);
        if (events.empty()) return view.runInteractive();
        const int rc = view.runScript(script);
        const viewer::ViewerStats& s = view.stats();
        const double paintMs = viewer::ViewerStats::median(s.paintFrameMs);
        fmt::print("painting: {} frames, median {:.1f} ms/frame ({:.1f} fps); stroke to first propagation: median {:.1f} ms over {} "
                   "strokes; full-resolution ray-cast: median {:.1f} ms\n",
                   s.paintFrameMs.size(), paintMs, paintMs > 0 ? 1e3 / paintMs : 0.0, viewer::ViewerStats::median(s.latencyMs), s.latencyMs.size(),
                   viewer::ViewerStats::median(s.raycastMs));
        return rc;
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const InputError& e) {
        std::fprintf(stderr, "vdbpaint-viewer: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vdbpaint-viewer: internal error: %s\n", e.what());
        return 2;
    }
}
