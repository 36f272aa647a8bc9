// Fusion quality on real data: 200 frames of 7-Scenes redkitchen at 6 mm, measured against the
// depth it was made from (SurfaceAccuracyMeter), for the raw projective TSDF and the re-distanced
// surface the DCC export writes.
#include "../TestData.h"

#include "vdbpaint/eval/SurfaceAccuracy.h"
#include "vdbpaint/export/Surface.h"
#include "vdbpaint/fusion/SequenceFusion.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <openvdb/math/Operators.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

SurfaceAccuracy measure(const openvdb::FloatGrid& grid, const SequenceReader& sequence,
                        const openvdb::FloatGrid* reference = nullptr)
{
    SurfaceAccuracyMeter meter(grid, 0.2, 4.0, 1, reference);
    for (size_t i : FrameRange{0, 200, 10}.indices(sequence.size())) meter.addFrame(sequence.read(i));
    return meter.result();
}

/// Median |grad| (dimensionless: metres per metre) by central differences over active voxels with
/// |value| < one voxel whose 6 face neighbours are all active.
double medianGradientNearSurface(const openvdb::FloatGrid& grid, size_t* samples)
{
    const double voxel = grid.voxelSize()[0];
    static const openvdb::Coord kFaces[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    std::vector<double> g;
    auto acc = grid.getConstAccessor();
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (!(std::abs(*it) < voxel)) continue;
        const openvdb::Coord c = it.getCoord();
        bool all = true;
        for (int k = 0; k < 6 && all; ++k) all = acc.isValueOn(c + kFaces[k]);
        if (!all) continue;
        const double gx = acc.getValue(c.offsetBy(1, 0, 0)) - acc.getValue(c.offsetBy(-1, 0, 0));
        const double gy = acc.getValue(c.offsetBy(0, 1, 0)) - acc.getValue(c.offsetBy(0, -1, 0));
        const double gz = acc.getValue(c.offsetBy(0, 0, 1)) - acc.getValue(c.offsetBy(0, 0, -1));
        g.push_back(std::sqrt(gx * gx + gy * gy + gz * gz) / (2.0 * voxel));
    }
    *samples = g.size();
    if (g.empty()) return 0.0;
    std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
    return g[g.size() / 2];
}

} // namespace

TEST(SevenScenesFusion, RedKitchen200FramesAccuracy)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const auto start = std::chrono::steady_clock::now();

    const auto sequence = openSequence(sharedData() / "7scenes-redkitchen");
    ASSERT_GE(sequence->size(), 200u);
    Scene scene(0.006, 0.024);
    TsdfIntegrator integrator(scene, FusionParams{});
    const SequenceFusionReport report = fuseSequence(*sequence, FrameRange{0, 200, 1}, integrator, /*strict=*/true);
    const double fuseSeconds = secondsSince(start);
    ASSERT_EQ(report.fused, 200u);
    EXPECT_TRUE(report.skipped.empty());
    std::printf("[ 7scenes ] fused 200 frames in %.2f s (median integration %.2f ms/frame), %llu active voxels\n",
                fuseSeconds, report.medianIntegrationMs(), static_cast<unsigned long long>(scene.activeVoxelCount()));

    auto t = std::chrono::steady_clock::now();
    const SurfaceAccuracy raw = measure(*scene.sdf, *sequence);
    std::printf("[ 7scenes ] sdf:     %zu points, %.1f%% in band, median |distance| %.2f mm, mean %.2f mm, %.1f%% within "
                "1 cm (%.2f s)\n",
                raw.points, 100.0 * raw.inBandFraction(), 1000.0 * raw.medianAbsDistance, 1000.0 * raw.meanAbsDistance,
                100.0 * raw.withinOneCmFraction(), secondsSince(t));

    t = std::chrono::steady_clock::now();
    const openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);
    const double redistanceSeconds = secondsSince(t);
    t = std::chrono::steady_clock::now();
    const SurfaceAccuracy redist = measure(*surface, *sequence, scene.sdf.get());
    std::printf("[ 7scenes ] surface: %zu points, %.1f%% in band, median |distance| %.2f mm, mean %.2f mm, %.1f%% within "
                "1 cm; zero crossing %.3f mm from the sdf's (re-distancing %.2f s, measuring %.2f s)\n",
                redist.points, 100.0 * redist.inBandFraction(), 1000.0 * redist.medianAbsDistance,
                1000.0 * redist.meanAbsDistance, 100.0 * redist.withinOneCmFraction(),
                1000.0 * redist.medianCrossingShift, redistanceSeconds, secondsSince(t));

    // 20 frames of 640x480 with mostly valid depth.
    EXPECT_GT(raw.points, 20u * 640u * 480u / 2u);
    EXPECT_EQ(raw.points, redist.points);
    EXPECT_LE(raw.medianAbsDistance, 0.0046);
    EXPECT_GE(raw.inBandFraction(), 0.90);
    // The surface keeps the fused zero crossing on every observed voxel; its values are distances,
    // larger than the flattened TSDF's (docs/performance.md, the exported surface).
    EXPECT_EQ(redist.inBand, raw.inBand);
    EXPECT_GT(redist.crossingPoints, raw.inBand * 9 / 10);
    EXPECT_LE(redist.medianCrossingShift, 0.0001);
    EXPECT_LE(redist.medianAbsDistance, 0.0055);

    size_t rawSamples = 0, redistSamples = 0;
    const double rawGrad = medianGradientNearSurface(*scene.sdf, &rawSamples);
    const double redistGrad = medianGradientNearSurface(*surface, &redistSamples);
    std::printf("[ 7scenes ] median |grad| within one voxel of the surface: sdf %.3f (%zu voxels), surface %.3f "
                "(%zu voxels)\n",
                rawGrad, rawSamples, redistGrad, redistSamples);
    ASSERT_GT(rawSamples, 10000u);
    ASSERT_GT(redistSamples, 10000u);
    EXPECT_GE(redistGrad, 0.9);
    EXPECT_LE(redistGrad, 1.1);
    // The fused raw TSDF is not a distance field either way. Measured: 0.72, i.e. below 1, not
    // above: averaging 200 views that disagree (depth noise, pose error) inside the +-truncation
    // window flattens the ramp (10 frames: 1.09). The 1/cos overestimate of projective distances
    // shows in a single view, checked below.
    EXPECT_TRUE(rawGrad < 0.9 || rawGrad > 1.1) << "raw TSDF median |grad| " << rawGrad << " looks like a distance field";

    Scene single(0.006, 0.024);
    TsdfIntegrator singleIntegrator(single, FusionParams{});
    singleIntegrator.integrate(sequence->read(0));
    size_t singleSamples = 0;
    const double singleGrad = medianGradientNearSurface(*single.sdf, &singleSamples);
    std::printf("[ 7scenes ] median |grad| of the raw TSDF of frame 0 alone: %.3f (%zu voxels)\n", singleGrad,
                singleSamples);
    ASSERT_GT(singleSamples, 10000u);
    EXPECT_GT(singleGrad, 1.1) << "projective distances overestimate the Euclidean distance (measured 1.52)";

    // Speed is the benchmarks' business (bench/), not asserted here; the time is only printed.
    std::printf("[ 7scenes ] total %.1f s\n", secondsSince(start));
}
