// Mean-field speed, 10 classes (ids 0..9), 2 cm voxels, 4 cm truncation. The scene is ScanNet
// scene0000_00 imported from the shared data set scannet-scene0000 when present (1.75 M band voxels),
// else a synthetic coloured room with two boxes (about 1.1 M). 18 dabs of classes 1..9 at
// spread-out surface points are solved to convergence once (fast solver, default parameters);
// every benchmark starts from a copy of that Q and runs with confidence skipping off. The argument
// is the number of TBB threads.
// - FullIteration: one step with every band voxel dirty; ms_per_Mvoxel = step time per 1e6 band voxels.
// - LocalStroke: one step(region) after a new 5 cm dab (region = its bounds + the radius); the
//   time column is ms per local update. The dab and the Q it changed are undone outside the timing.
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/ScanImport.h"

#include "SyntheticRoom.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace {

using namespace vdbpaint;

constexpr double kVoxel = 0.02, kTruncation = 0.04, kDabRadius = 0.05;
constexpr int kPaintedClasses = 9, kDabs = 2 * kPaintedClasses;

/// @a count surface voxels (|sdf| <= one voxel) spread out by farthest-point sampling over the
/// first surface voxel of every leaf, in world metres.
std::vector<Eigen::Vector3d> spreadSurfacePoints(const Scene& scene, int count)
{
    std::vector<Eigen::Vector3d> candidates;
    for (auto leaf = scene.sdf->tree().cbeginLeaf(); leaf; ++leaf)
        for (auto it = leaf->cbeginValueOn(); it; ++it)
            if (std::abs(*it) <= kVoxel) {
                const openvdb::Vec3d p = scene.transform()->indexToWorld(it.getCoord());
                candidates.emplace_back(p.x(), p.y(), p.z());
                break;
            }
    std::vector<double> nearest(candidates.size(), std::numeric_limits<double>::max());
    std::vector<Eigen::Vector3d> points;
    size_t next = 0;
    for (int i = 0; i < count; ++i) {
        points.push_back(candidates[next]);
        for (size_t c = 0; c < candidates.size(); ++c) nearest[c] = std::min(nearest[c], (candidates[c] - points.back()).squaredNorm());
        next = size_t(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
    }
    return points;
}

MeanFieldParams paramsFor(MeanFieldMethod method, int fastStencilSize = MeanFieldParams{}.fastStencilSize, bool vectorised = true)
{
    MeanFieldParams p;
    p.method = method;
    p.fastStencilSize = fastStencilSize;
    p.vectorised = vectorised;
    p.confidence = 2.0; // no confidence skipping: every scheduled voxel is updated
    return p;
}

struct Prepared {
    Scene scene{kVoxel, kTruncation}; ///< with user labels and converged Q
    std::string source;
    Eigen::Vector3d strokePoint; ///< where BM_MeanFieldLocalStroke paints: far from every dab
    int convergenceIterations = 0;
};

Prepared prepare()
{
    Prepared p;
    const std::filesystem::path scan =
        std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000" / "scene0000_00.labels.ply";
    if (std::filesystem::exists(scan)) {
        ImportParams params;
        params.truncation = kTruncation;
        p.scene = importScan(readPly(scan), params);
        p.source = "scannet scene0000_00";
    } else {
        p.scene = bench::syntheticRoom(kVoxel, kTruncation, false);
        p.source = "synthetic room";
    }
    p.scene.classes = ClassTable();
    for (int c = 1; c <= kPaintedClasses; ++c) p.scene.classes.add("class" + std::to_string(c));
    const std::vector<Eigen::Vector3d> points = spreadSurfacePoints(p.scene, kDabs + 1);
    MeanFieldSolver solver(p.scene, MeanFieldParams{}); // as the app converges: with confidence skipping
    for (int i = 0; i < kDabs; ++i) solver.markDirty(paintUserLabels(p.scene, 1 + i % kPaintedClasses, kDabRadius, {points[i]}).bounds());
    p.strokePoint = points[kDabs];
    p.convergenceIterations = solveToConvergence(solver, 1000).iterations;
    return p;
}

const Prepared& prepared()
{
    static const Prepared p = prepare();
    return p;
}

/// A scene sharing @a base's read-only grids, with its own user labels and Q.
Scene workingCopy(const Scene& base)
{
    Scene s(base.voxelSize(), base.truncation());
    s.sdf = base.sdf;
    s.weight = base.weight;
    s.color = base.color;
    s.classes = base.classes;
    s.userLabel = base.userLabel->deepCopy();
    s.labelQ = base.labelQ->deepCopy();
    return s;
}

void setCommonCounters(benchmark::State& state, const MeanFieldSolver& solver)
{
    state.SetLabel(prepared().source);
    state.counters["band_voxels"] = double(solver.bandVoxelCount());
    state.counters["stencil"] = double(solver.stencilSize());
    state.counters["converge_iters"] = prepared().convergenceIterations;
}

void BM_MeanFieldFullIteration(benchmark::State& state, MeanFieldMethod method, bool vectorised)
{
    const Prepared& base = prepared(); // before limiting the threads: converges once, at full width
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    Scene scene = workingCopy(base.scene);
    MeanFieldSolver solver(scene, method == MeanFieldMethod::Fast ? paramsFor(method, static_cast<int>(state.range(1)), vectorised)
                                                                  : paramsFor(method, MeanFieldParams{}.fastStencilSize, vectorised));
    const openvdb::CoordBBox bounds = scene.labelQ->evalActiveVoxelBoundingBox();
    size_t updated = 0;
    double ms = 0.0;
    for (auto _ : state) {
        state.PauseTiming();
        solver.markDirty(bounds);
        state.ResumeTiming();
        const auto start = std::chrono::steady_clock::now();
        updated += solver.step().voxelsUpdated;
        ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    setCommonCounters(state, solver);
    state.counters["avx512"] = solver.vectorisedMessages() ? 1.0 : 0.0;
    state.SetItemsProcessed(static_cast<int64_t>(updated));
    state.counters["ms_per_Mvoxel"] = ms / double(state.iterations()) / (double(solver.bandVoxelCount()) * 1e-6);
}

void BM_MeanFieldLocalStroke(benchmark::State& state, MeanFieldMethod method)
{
    const Prepared& base = prepared();
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
    Scene scene = workingCopy(base.scene);
    MeanFieldSolver solver(scene, paramsFor(method));
    const auto topClass = [&](const Eigen::Vector3d& p) {
        const openvdb::Coord ijk = scene.transform()->worldToIndexCellCentered(openvdb::Vec3d(p.x(), p.y(), p.z()));
        return ClassDistribution::unpack(scene.labelQ->tree().getValue(ijk)).top();
    };
    const int classId = std::max(0, topClass(base.strokePoint)) % kPaintedClasses + 1; // not the label there
    const auto paint = [&] { return paintUserLabels(scene, classId, kDabRadius, {base.strokePoint}); };

    UserLabelEdit edit = paint();
    const openvdb::CoordBBox region = edit.bounds().expandBy(static_cast<int>(std::ceil(solver.params().radius / scene.voxelSize())));
    undo(scene, edit);
    // The step rewrites Q only in the leaves it visits, those meeting the region: restored after each.
    using QLeaf = openvdb::Int64Tree::LeafNodeType;
    std::vector<std::pair<QLeaf*, std::array<int64_t, QLeaf::SIZE>>> saved;
    for (auto leaf = scene.labelQ->tree().beginLeaf(); leaf; ++leaf)
        if (region.hasOverlap(leaf->getNodeBoundingBox())) {
            saved.emplace_back(&*leaf, std::array<int64_t, QLeaf::SIZE>{});
            std::copy_n(leaf->buffer().data(), QLeaf::SIZE, saved.back().second.begin());
        }

    size_t updated = 0;
    for (auto _ : state) {
        state.PauseTiming();
        edit = paint();
        solver.markDirty(edit.bounds());
        state.ResumeTiming();
        updated += solver.step(region).voxelsUpdated;
        state.PauseTiming();
        undo(scene, edit);
        for (const auto& [leaf, values] : saved) std::copy(values.begin(), values.end(), leaf->buffer().data());
        state.ResumeTiming();
    }
    setCommonCounters(state, solver);
    state.SetItemsProcessed(static_cast<int64_t>(updated));
    state.counters["voxels_per_update"] = benchmark::Counter(double(updated), benchmark::Counter::kAvgIterations);
}

// Fast: (threads, stencil offsets); 40 is the default, 24 trades agreement for speed, 48 and 72 speed for agreement.
BENCHMARK_CAPTURE(BM_MeanFieldFullIteration, fast, MeanFieldMethod::Fast, true)->ArgNames({"threads", "stencil"})
    ->Args({1, 40})->Args({2, 40})->Args({2, 24})->Args({2, 48})->Args({2, 72})->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(3)->Repetitions(3)->ReportAggregatesOnly(true);
// The portable message loop, as on CPUs without AVX-512 (the counter avx512 says which kernel ran).
BENCHMARK_CAPTURE(BM_MeanFieldFullIteration, fast_portable, MeanFieldMethod::Fast, false)->ArgNames({"threads", "stencil"})
    ->Args({1, 40})->Args({2, 40})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_MeanFieldFullIteration, reference, MeanFieldMethod::Reference, true)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_MeanFieldLocalStroke, fast, MeanFieldMethod::Fast)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(50)->Repetitions(3)->ReportAggregatesOnly(true);

} // namespace
