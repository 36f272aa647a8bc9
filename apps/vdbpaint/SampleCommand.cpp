// vdbpaint sample: renders the built-in synthetic room (or a scene file) into an RGB-D sequence
// with ground-truth labels, in the 7-Scenes layout 'vdbpaint fuse' reads.
#include "Commands.h"
#include "../common/CliChecks.h"
#include "Progress.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/sample/SyntheticScene.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <regex>

namespace vdbpaint::cli {

namespace {

struct SampleArgs {
    std::string output;
    std::string scene;
    std::string size = "320x240";
    sample::SampleOptions options;
};

void parseSize(const std::string& text, sample::SampleOptions& options)
{
    static const std::regex widthByHeight(R"((\d{1,5})x(\d{1,5}))");
    std::smatch m;
    if (!std::regex_match(text, m, widthByHeight) || std::stoi(m[1]) < 1 || std::stoi(m[2]) < 1)
        throw InputError(fmt::format("--size: expected WxH in pixels (e.g. 320x240), got '{}'", text));
    options.width = std::stoi(m[1]);
    options.height = std::stoi(m[2]);
}

void runSample(SampleArgs& args)
{
    parseSize(args.size, args.options);
    const auto scene = args.scene.empty() ? sample::SyntheticScene::builtin() : sample::SyntheticScene::load(args.scene);
    const std::string sceneName = args.scene.empty() ? "the built-in room (samples/room.json)" : args.scene;
    spdlog::info("rendering {} frames of {} at {}x{}, {}", args.options.frames, sceneName, args.options.width,
                 args.options.height, args.options.noise ? fmt::format("Kinect-like noise, seed {}", args.options.seed) : "no noise");

    const int total = args.options.frames;
    const auto start = std::chrono::steady_clock::now();
    ProgressBar bar("rendering");
    sample::writeSampleSequence(scene, args.output, args.options,
                                [&](int done) { bar.update(size_t(done), size_t(total)); });
    bar.finish();
    const double seconds = secondsSince(start);

    spdlog::info("wrote {} frames to {} in {:.2f} s: frame-NNNNNN.{{color,depth,label,instance}}.png, "
                 "frame-NNNNNN.pose.txt, camera-intrinsics.txt, classes.txt",
                 total, args.output, seconds);
}

} // namespace

void addSampleCommand(CLI::App& app)
{
    auto args = std::make_shared<SampleArgs>();
    CLI::App* cmd = app.add_subcommand(
        "sample", "Render a synthetic indoor scene (default: the built-in room) into a 7-Scenes-style RGB-D "
                  "sequence with camera poses and per-pixel class and instance labels");
    cmd->add_option("-o,--output", args->output, "Output folder (created if needed)")->required();
    cmd->add_option("--scene", args->scene,
                    "Scene description (JSON, see samples/room.json); default: the built-in room, identical to "
                    "samples/room.json");
    cmd->add_option("--frames", args->options.frames, "Number of frames along the orbit")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
    cmd->add_option("--size", args->size, "Image size WxH in pixels")->capture_default_str();
    cmd->add_option("--seed", args->options.seed, "Noise seed (same seed, same files)")->capture_default_str();
    cmd->add_option("--orbit-radius-scale", args->options.orbit.radiusScale,
                    "Scale the scene's camera orbit radius (e.g. 0.7 for a second rendering from nearer)")
        ->capture_default_str();
    cmd->add_option("--orbit-height-offset", args->options.orbit.heightOffset, "Raise (or, negative, lower) the camera orbit, metres")
        ->capture_default_str();
    cmd->add_option("--orbit-phase", args->options.orbit.phaseDegrees, "Start the orbit this many degrees further round")
        ->capture_default_str();
    cmd->add_flag("--noise,!--no-noise", args->options.noise,
                  "Apply the Kinect-like depth noise model (default) or write exact depth");
    cmd->callback([args] { runSample(*args); });
}

} // namespace vdbpaint::cli
