// Tracking speed: ms per 640x480 frame for FrameTracker::track (ray cast of the model from the
// last pose, pyramids, point-to-plane ICP), 6 mm voxels, 24 mm truncation. The model is fused
// from 7scenes-redkitchen frames 0-29 at their ground-truth poses when the shared data set is
// present, else from the built-in synthetic sample rendered at 640x480; each iteration tracks
// frame 30 from frame 29's pose. The argument is the number of TBB threads. The counters split
// the time into the ray cast and the alignment.
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/sample/SyntheticScene.h"
#include "vdbpaint/track/FrameTracker.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <random>

namespace {

constexpr size_t kModelFrames = 30;

std::vector<vdbpaint::RgbdFrame> trackingFrames(std::string& source)
{
    std::vector<vdbpaint::RgbdFrame> frames;
    const std::filesystem::path real = std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "7scenes-redkitchen";
    if (std::filesystem::exists(real)) {
        auto seq = vdbpaint::openSequence(real);
        for (size_t i = 0; i <= kModelFrames; ++i) frames.push_back(seq->read(i));
        source = "7scenes-redkitchen";
        return frames;
    }
    const auto scene = vdbpaint::sample::SyntheticScene::builtin();
    const vdbpaint::Intrinsics k{585, 585, 320, 240, 640, 480};
    std::mt19937_64 rng(1);
    const auto path = scene.cameraPath(360);
    for (size_t i = 0; i <= kModelFrames; ++i) {
        auto r = scene.render(k, path[i], true, rng);
        vdbpaint::RgbdFrame f;
        f.depth = r.depth;
        f.color = r.color;
        f.intrinsics = k;
        f.cameraToWorld = path[i];
        frames.push_back(f);
    }
    source = "synthetic sample";
    return frames;
}

void BM_Track640x480(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    static std::string source;
    static const std::vector<vdbpaint::RgbdFrame> frames = trackingFrames(source);
    vdbpaint::Scene scene(0.006, 0.024);
    {
        vdbpaint::TsdfIntegrator integrator(scene, vdbpaint::FusionParams{});
        for (size_t i = 0; i < kModelFrames; ++i) integrator.integrate(frames[i]);
    }
    vdbpaint::FrameTracker tracker(scene, vdbpaint::TrackingParams{});
    double modelViewMs = 0.0, alignMs = 0.0, inliers = 0.0;
    size_t n = 0;
    for (auto _ : state) {
        tracker.start(frames[kModelFrames - 1].cameraToWorld);
        const vdbpaint::TrackingResult r = tracker.track(frames[kModelFrames].depth, frames[kModelFrames].intrinsics);
        if (r.state != vdbpaint::TrackingState::Tracked) state.SkipWithError(("lost: " + r.reason).c_str());
        modelViewMs += r.modelViewMs;
        alignMs += r.alignMs;
        inliers += double(r.inliers);
        ++n;
    }
    state.SetLabel(source);
    state.counters["model_view_ms"] = benchmark::Counter(modelViewMs / double(n));
    state.counters["align_ms"] = benchmark::Counter(alignMs / double(n));
    state.counters["inliers"] = benchmark::Counter(inliers / double(n));
}
BENCHMARK(BM_Track640x480)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(30)->Repetitions(5)->ReportAggregatesOnly(true);

} // namespace
