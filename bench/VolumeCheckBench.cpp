// What checking a volume costs when it is loaded (scene/VolumeCheck.h): every grid's values and
// its checksum, against reading the file. ScanNet scene0000_00 imported at 2 cm from the shared
// data set scannet-scene0000 when present, else the synthetic room; with label, user_label and
// label_q grids as a labelled volume has. ms per million active voxels of all grids (ms_per_Mvox).
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/ScanImport.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include "SyntheticRoom.h"

#include <benchmark/benchmark.h>
#include <openvdb/tools/ValueTransformer.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <filesystem>

namespace {

using namespace vdbpaint;

/// The scene with a label grid (class 1 everywhere), user labels and Q on its topology.
Scene labelledScene()
{
    const std::filesystem::path scan =
        std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000" / "scene0000_00.labels.ply";
    Scene s = std::filesystem::exists(scan) ? importScan(readPly(scan), ImportParams{}) : bench::syntheticRoom(0.02, 0.08, true);
    s.classes.add("thing");
    s.label = s.createLabelGrid("label");
    s.label->tree().topologyUnion(s.sdf->tree());
    openvdb::tools::foreach(s.label->beginValueOn(), [](const openvdb::Int32Grid::ValueOnIter& it) { it.setValue(1); });
    s.userLabel = s.label->deepCopy();
    s.userLabel->setName("user_label");
    s.labelQ = openvdb::Int64Grid::create(0);
    s.labelQ->setName("label_q");
    s.labelQ->setTransform(s.transform());
    s.labelQ->tree().topologyUnion(s.sdf->tree());
    openvdb::tools::foreach(s.labelQ->beginValueOn(), [](const openvdb::Int64Grid::ValueOnIter& it) { it.setValue(ClassDistribution::certain(1)); });
    return s;
}

/// The labelled scene saved once; the file and its grids.
struct SavedScene {
    std::filesystem::path file;
    openvdb::GridPtrVecPtr grids;
    openvdb::MetaMap::Ptr meta;
    double activeVoxels = 0;
    ~SavedScene() { std::filesystem::remove(file); }
};

const SavedScene& saved()
{
    static const SavedScene s = [] {
        SavedScene out;
        out.file = std::filesystem::temp_directory_path() / ("vdbpaint-bench-check-" + std::to_string(::getpid()) + ".vdb");
        labelledScene().save(out.file);
        out.grids = readVdb(out.file, &out.meta);
        for (const auto& g : *out.grids) out.activeVoxels += double(g->activeVoxelCount());
        return out;
    }();
    return s;
}

void report(benchmark::State& state)
{
    state.counters["active_voxels"] = saved().activeVoxels;
    state.counters["ms_per_Mvox"] = benchmark::Counter(saved().activeVoxels / 1e9, benchmark::Counter::kIsIterationInvariantRate |
                                                                                  benchmark::Counter::kInvert);
}

void BM_ReadVdb(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(readVdb(saved().file));
    report(state);
}

void BM_VolumeProblems(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(volumeProblems(*saved().grids, *saved().meta));
    report(state);
}

void BM_VolumeChecksum(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(volumeChecksum(*saved().grids));
    report(state);
}

} // namespace

BENCHMARK(BM_ReadVdb)->ArgName("threads")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VolumeProblems)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VolumeChecksum)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
