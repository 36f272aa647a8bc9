// Surface segmentation speed (segment/SurfaceSegmentation.h, default parameters), 2 cm voxels,
// 4 cm truncation: ScanNet scene0000_00 imported from the shared data set scannet-scene0000 when
// present, else the synthetic room with checkered colours. The argument is the number of TBB
// threads; s_per_Mband = seconds per 1e6 band voxels (active sdf voxels with |sdf| < truncation).
#include "vdbpaint/scene/ScanImport.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include "SyntheticRoom.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>

namespace {

using namespace vdbpaint;

constexpr double kVoxel = 0.02, kTruncation = 0.04;

Scene loadScene()
{
    const std::filesystem::path scan =
        std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000" / "scene0000_00.labels.ply";
    if (!std::filesystem::exists(scan)) return bench::syntheticRoom(kVoxel, kTruncation, true);
    ImportParams params;
    params.truncation = kTruncation;
    return importScan(readPly(scan), params);
}

const Scene& scene()
{
    static const Scene s = loadScene();
    return s;
}

size_t bandVoxels(const Scene& s)
{
    size_t n = 0;
    for (auto it = s.sdf->cbeginValueOn(); it; ++it) n += std::abs(*it) < s.truncation();
    return n;
}

void BM_SegmentSurface(benchmark::State& state)
{
    const Scene& s = scene();
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    SegmentationStats stats;
    for (auto _ : state) benchmark::DoNotOptimize(segmentSurface(s, SegmentationParams{}, &stats));
    const double band = double(bandVoxels(s));
    state.counters["band_voxels"] = band;
    state.counters["surface_voxels"] = double(stats.surfaceVoxels);
    state.counters["segments"] = double(stats.segments);
    state.counters["s_per_Mband"] = benchmark::Counter(band / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_SegmentSurface)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

} // namespace
