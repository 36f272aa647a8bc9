// Feature extraction speed (paper section 6.2 and the Table III baselines) over every band voxel
// (active sdf, |sdf| < truncation) of a scene. The scene is ScanNet scene0000_00 imported from
// the shared data set scannet-scene0000 with ImportParams{} (2 cm voxels, 8 cm truncation) when
// present, else a synthetic 8 x 6 x 3 m coloured room with two boxes (2 cm, 8 cm). The frame is
// estimated (estimateSceneFrame, no given up). The argument is the number of TBB threads.
// - FeatureCompute/<kind>: compute() over the band voxels in leaf order, in batches of 8192
//   voxels into one reused buffer (the path of training samples and batched prediction).
// - FeatureLeaf/<kind>: computeLeaf() for every leaf, leaves in a TBB parallel_for, per-thread
//   buffers (the path of leaf-by-leaf prediction).
// - FeatureRefresh/<kind>: refresh(), the per-voxel colour conversion after the scene changed
//   (voxels_per_s counts active voxels).
// voxels_per_s = band voxels (or active voxels) per wall-clock second.
#include "vdbpaint/learn/BaselineFeatures.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/learn/VoxelOrientedPatch.h"
#include "vdbpaint/scene/ScanImport.h"

#include "SyntheticRoom.h"

#include <benchmark/benchmark.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace vdbpaint;

constexpr double kVoxel = 0.02, kTruncation = 0.08;
constexpr size_t kBatch = 8192;

struct Prepared {
    Scene scene{kVoxel, kTruncation};
    std::string source;
    SceneFrame frame;
    std::vector<openvdb::Coord> band;   ///< band voxels in leaf order
    std::vector<openvdb::Coord> leaves; ///< origins of the leaves with band voxels
};

Prepared prepare()
{
    Prepared p;
    const std::filesystem::path scan =
        std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000" / "scene0000_00.labels.ply";
    if (std::filesystem::exists(scan)) {
        p.scene = importScan(readPly(scan), ImportParams{});
        p.source = "scannet scene0000_00";
    } else {
        p.scene = bench::syntheticRoom(kVoxel, kTruncation, true);
        p.source = "synthetic room";
    }
    p.frame = estimateSceneFrame(p.scene);
    const float trunc = static_cast<float>(p.scene.truncation());
    for (auto leaf = p.scene.sdf->tree().cbeginLeaf(); leaf; ++leaf) {
        const size_t before = p.band.size();
        for (auto it = leaf->cbeginValueOn(); it; ++it)
            if (std::abs(*it) < trunc) p.band.push_back(it.getCoord());
        if (p.band.size() > before) p.leaves.push_back(leaf->origin());
    }
    return p;
}

const Prepared& prepared()
{
    static const Prepared p = prepare();
    return p;
}

enum class Kind { Vop, BoxPairs, ColourProbe, DepthProbe };

/// One extractor of each kind over the prepared scene, built once (at full width).
VoxelFeatures& extractor(Kind kind)
{
    static std::array<std::unique_ptr<VoxelFeatures>, 4> made;
    std::unique_ptr<VoxelFeatures>& f = made[static_cast<int>(kind)];
    if (!f) {
        const Prepared& p = prepared();
        switch (kind) {
        case Kind::Vop: f = std::make_unique<VoxelOrientedPatch>(p.scene, p.frame); break;
        case Kind::BoxPairs: f = std::make_unique<BoxColourDifference>(p.scene, p.frame); break;
        case Kind::ColourProbe: f = std::make_unique<ColourProbe>(p.scene, p.frame); break;
        case Kind::DepthProbe: f = std::make_unique<DepthProbe>(p.scene, p.frame); break;
        }
    }
    return *f;
}

void setCounters(benchmark::State& state, const VoxelFeatures& f, double voxels)
{
    const Prepared& p = prepared();
    state.SetLabel(p.source + ", " + f.name() + ", up " + std::to_string(p.frame.up.x()) + "," + std::to_string(p.frame.up.y()) + "," +
                   std::to_string(p.frame.up.z()));
    state.counters["voxels_per_s"] = benchmark::Counter(voxels, benchmark::Counter::kIsRate);
    state.counters["band_voxels"] = double(p.band.size());
    state.counters["dimension"] = f.dimension();
}

void BM_FeatureCompute(benchmark::State& state, Kind kind)
{
    const VoxelFeatures& f = extractor(kind); // before limiting the threads
    const Prepared& p = prepared();
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    std::vector<float> out(kBatch * size_t(f.dimension()));
    std::vector<std::vector<openvdb::Coord>> batches;
    for (size_t begin = 0; begin < p.band.size(); begin += kBatch)
        batches.emplace_back(p.band.begin() + long(begin), p.band.begin() + long(std::min(p.band.size(), begin + kBatch)));
    double voxels = 0;
    for (auto _ : state) {
        for (const auto& batch : batches) {
            f.compute(batch, out.data());
            benchmark::DoNotOptimize(out.data());
        }
        voxels += double(p.band.size());
    }
    setCounters(state, f, voxels);
}

void BM_FeatureLeaf(benchmark::State& state, Kind kind)
{
    const VoxelFeatures& f = extractor(kind);
    const Prepared& p = prepared();
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    struct Buffers {
        std::vector<int> offsets;
        std::vector<float> out;
        size_t count = 0;
    };
    tbb::enumerable_thread_specific<Buffers> buffers;
    double voxels = 0;
    for (auto _ : state) {
        tbb::parallel_for(size_t(0), p.leaves.size(), [&](size_t i) {
            Buffers& b = buffers.local();
            f.computeLeaf(p.leaves[i], b.offsets, b.out);
            b.count += b.offsets.size();
            benchmark::DoNotOptimize(b.out.data());
        });
        voxels += double(p.band.size());
    }
    setCounters(state, f, voxels);
}

void BM_FeatureRefresh(benchmark::State& state, Kind kind)
{
    VoxelFeatures& f = extractor(kind);
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    double voxels = 0;
    for (auto _ : state) {
        f.refresh();
        voxels += double(prepared().scene.activeVoxelCount());
    }
    setCounters(state, f, voxels);
}

void BM_FeatureSceneFrame(benchmark::State& state)
{
    const Prepared& p = prepared();
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    SceneFrame frame;
    for (auto _ : state) frame = estimateSceneFrame(p.scene);
    state.SetLabel(p.source + ", up " + std::to_string(frame.up.x()) + "," + std::to_string(frame.up.y()) + "," + std::to_string(frame.up.z()) +
                   ", floor " + std::to_string(frame.floorHeight) + " m");
    state.counters["surface_voxels"] = double(frame.surfaceVoxels);
}

#define FEATURE_BENCH(fn, name, kind)                                                                                      \
    BENCHMARK_CAPTURE(fn, name, kind)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime() \
        ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)

FEATURE_BENCH(BM_FeatureCompute, vop, Kind::Vop);
FEATURE_BENCH(BM_FeatureLeaf, vop, Kind::Vop);
FEATURE_BENCH(BM_FeatureCompute, box_pairs, Kind::BoxPairs);
FEATURE_BENCH(BM_FeatureLeaf, box_pairs, Kind::BoxPairs);
FEATURE_BENCH(BM_FeatureCompute, colour_probe, Kind::ColourProbe);
FEATURE_BENCH(BM_FeatureLeaf, colour_probe, Kind::ColourProbe);
FEATURE_BENCH(BM_FeatureCompute, depth_probe, Kind::DepthProbe);
FEATURE_BENCH(BM_FeatureLeaf, depth_probe, Kind::DepthProbe);
FEATURE_BENCH(BM_FeatureRefresh, vop, Kind::Vop);
FEATURE_BENCH(BM_FeatureRefresh, depth_probe, Kind::DepthProbe);
BENCHMARK(BM_FeatureSceneFrame)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

} // namespace
