// Integration speed: ms per 640x480 frame at 6 mm voxels, 24 mm truncation, colour on.
// Frames come from the shared data set 7scenes-redkitchen (real Kinect data) when present, else from
// the built-in synthetic sample rendered at 640x480. The argument is the number of TBB threads. Each iteration integrates the next of 100
// preloaded frames into one persistent scene, so the figure is steady-state (allocation included).
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/sample/SyntheticScene.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <random>

namespace {

std::vector<vdbpaint::RgbdFrame> loadFrames(std::string& source)
{
    std::vector<vdbpaint::RgbdFrame> frames;
    const std::filesystem::path real = std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "7scenes-redkitchen";
    if (std::filesystem::exists(real)) {
        auto seq = vdbpaint::openSequence(real);
        for (size_t i = 0; i < 100; ++i) {
            frames.push_back(seq->read(i));
        }
        source = "7scenes-redkitchen";
        return frames;
    }
    const auto scene = vdbpaint::sample::SyntheticScene::builtin();
    vdbpaint::Intrinsics k{585, 585, 320, 240, 640, 480};
    std::mt19937_64 rng(1);
    for (const auto& pose : scene.cameraPath(100)) {
        auto r = scene.render(k, pose, true, rng);
        vdbpaint::RgbdFrame f;
        f.depth = r.depth;
        f.color = r.color;
        f.intrinsics = k;
        f.cameraToWorld = pose;
        frames.push_back(f);
    }
    source = "synthetic sample";
    return frames;
}

void BM_Integrate640x480(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    static std::string source;
    static const std::vector<vdbpaint::RgbdFrame> frames = loadFrames(source);
    vdbpaint::Scene scene(0.006, 0.024);
    vdbpaint::TsdfIntegrator integrator(scene, vdbpaint::FusionParams{});
    size_t n = 0, voxels = 0, leaves = 0, bricks = 0;
    for (auto _ : state) {
        const vdbpaint::IntegrationStats stats = integrator.integrate(frames[n % frames.size()]);
        voxels += stats.voxelsUpdated;
        leaves += stats.leaves;
        bricks += stats.bricks;
        ++n;
    }
    state.SetLabel(source);
    state.counters["voxels_per_frame"] = benchmark::Counter(double(voxels) / double(n));
    // Visited voxels are 64 per brick: what the projection pass costs, against what is updated.
    state.counters["leaves_per_frame"] = benchmark::Counter(double(leaves) / double(n));
    state.counters["bricks_per_frame"] = benchmark::Counter(double(bricks) / double(n));
}
BENCHMARK(BM_Integrate640x480)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(100)->Repetitions(5)->ReportAggregatesOnly(true);

} // namespace

BENCHMARK_MAIN();
