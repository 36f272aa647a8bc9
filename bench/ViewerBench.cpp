// The viewer's per-frame work without the window: ray-casting the view (SurfaceView) at each level
// of detail, recolouring it from Q, and a painting frame (one brush segment through the picking and
// visibility code, a focused mean-field tick of 12 ms, recolouring). 1024x768, the viewer's
// default camera over ScanNet scene0000_00 at 2 cm when the shared data folder has it, else the synthetic
// room. The VTK draw on top (about 10-15 ms on llvmpipe) is measured by the viewer's scripted runs.
#include "SyntheticRoom.h"

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/render/SurfaceSplat.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/scene/ScanImport.h"
#include "vdbpaint/session/PaintSession.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

namespace {

using namespace vdbpaint;

constexpr int kWidth = 1024, kHeight = 768;
constexpr double kFovDegrees = 45.0;

struct Prepared {
    Scene scene{0.02, 0.08};
    std::string source;
    Intrinsics camera;
    Pose pose;
    RayCastOptions range;
};

const Prepared& prepared()
{
    static const Prepared p = [] {
        Prepared p;
        const std::filesystem::path data = std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000";
        if (std::filesystem::exists(data / "scene0000_00.labels.ply")) {
            p.scene = importScan(readPly(data / "scene0000_00.labels.ply"), ImportParams{});
            p.scene.classes = ClassTable::read(data / "nyu40-classes.txt");
            p.source = "scannet scene0000_00";
        } else {
            p.scene = bench::syntheticRoom(0.02, 0.08, true);
            for (int c = 1; c <= 9; ++c) p.scene.classes.add("class" + std::to_string(c));
            p.source = "synthetic room";
        }
        // The viewer's default camera: from above and in front, the bounding sphere in view.
        const openvdb::CoordBBox box = p.scene.sdf->evalActiveVoxelBoundingBox();
        const openvdb::Vec3d lo = p.scene.transform()->indexToWorld(box.min()), hi = p.scene.transform()->indexToWorld(box.max());
        const Eigen::Vector3d a(lo.x(), lo.y(), lo.z()), b(hi.x(), hi.y(), hi.z()), centre = 0.5 * (a + b);
        const double fov = kFovDegrees * M_PI / 180.0, elevation = 55.0 * M_PI / 180.0;
        const double distance = 0.5 * (b - a).norm() / std::sin(0.5 * fov) * 0.8;
        p.pose = lookAt(centre + distance * Eigen::Vector3d(0, -std::cos(elevation), std::sin(elevation)), centre);
        p.camera.width = kWidth;
        p.camera.height = kHeight;
        p.camera.fx = p.camera.fy = 0.5 * kHeight / std::tan(0.5 * fov);
        p.camera.cx = 0.5 * kWidth - 0.5;
        p.camera.cy = 0.5 * kHeight - 0.5;
        p.range.minDepth = 0.02;
        p.range.maxDepth = 2.5 * distance;
        return p;
    }();
    return p;
}

void BM_SurfaceViewCast(benchmark::State& state)
{
    const Prepared& p = prepared();
    size_t seen = 0;
    for (auto _ : state) {
        const SurfaceView view(p.scene, p.camera, p.pose, static_cast<int>(state.range(0)), p.range);
        seen = view.surfacePixels();
    }
    state.SetLabel(p.source);
    state.counters["surface_pixels"] = double(seen);
}
BENCHMARK(BM_SurfaceViewCast)->ArgName("scale")->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

/// The full-resolution view splatted from the scene's surface points (render/SurfaceSplat.h),
/// which are extracted once (BM_SurfacePointsOfTheScene): the per-frame cost whether or not the
/// camera moves.
void BM_SurfaceViewSplat(benchmark::State& state)
{
    const Prepared& p = prepared();
    VisibleSurface surface(kPictureBandVoxels);
    const std::vector<SurfacePoint>& points = surface.extractAll(p.scene);
    SurfaceSplat splat;
    size_t seen = 0;
    for (auto _ : state) {
        splat.render(points, p.camera, p.pose, p.scene.voxelSize());
        const SurfaceView view(p.scene, p.camera, p.pose, splat.renderedView(points));
        seen = view.surfacePixels();
    }
    state.SetLabel(p.source);
    state.counters["surface_pixels"] = double(seen);
    state.counters["points"] = double(points.size());
}
BENCHMARK(BM_SurfaceViewSplat)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// Extracting every surface point of the scene, once per change of its geometry.
void BM_SurfacePointsOfTheScene(benchmark::State& state)
{
    const Prepared& p = prepared();
    VisibleSurface surface(kPictureBandVoxels);
    size_t points = 0;
    for (auto _ : state) points = surface.extractAll(p.scene).size();
    state.SetLabel(p.source);
    state.counters["points"] = double(points);
}
BENCHMARK(BM_SurfacePointsOfTheScene)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_SurfaceViewCompose(benchmark::State& state)
{
    const Prepared& p = prepared();
    Scene scene = p.scene;
    MeanFieldSolver solver(scene, MeanFieldParams{}); // creates Q
    const SurfaceView view(scene, p.camera, p.pose, 1, p.range);
    for (auto _ : state) benchmark::DoNotOptimize(view.compose(scene, DisplayMode::Blend, {}).data);
    state.SetLabel(p.source);
}
BENCHMARK(BM_SurfaceViewCompose)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// One painting frame: the brush moves 4 pixels along a row of the view.
void BM_ViewerPaintFrame(benchmark::State& state)
{
    const Prepared& p = prepared();
    PaintSession session(p.scene, SessionParams{});
    const SurfaceView view(session.scene(), p.camera, p.pose, 1, p.range);
    std::optional<Eigen::Vector3d> last;
    int u = 200, painted = 0;
    for (auto _ : state) {
        u = u >= kWidth - 200 ? 200 : u + 4;
        const std::optional<Eigen::Vector3d> hit = view.pick(u, 0.6 * kHeight);
        if (hit) {
            Stroke s;
            s.kind = Stroke::Kind::Paint;
            s.classId = session.scene().classes.classes()[1 + (u / 200) % 3].id;
            s.radius = 0.05;
            if (last) s.points.push_back(*last);
            s.points.push_back(*hit);
            painted += session.applyStroke(s, view.visibleVoxels(session.scene()), last.has_value());
        }
        last = hit;
        session.tick(12.0, hit);
        benchmark::DoNotOptimize(view.compose(session.scene(), DisplayMode::Blend, {}).data);
    }
    state.SetLabel(p.source);
    state.counters["painted_segments"] = double(painted);
}
BENCHMARK(BM_ViewerPaintFrame)->Unit(benchmark::kMillisecond)->Iterations(100)->Repetitions(3)->ReportAggregatesOnly(true);

} // namespace
