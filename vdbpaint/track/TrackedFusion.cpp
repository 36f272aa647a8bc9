#include "vdbpaint/track/TrackedFusion.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/track/internal/PointMaps.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace vdbpaint {

double TrackedFusionReport::median(std::vector<double> values)
{
    if (values.empty()) return 0.0;
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
}

double trajectoryTime(const SequenceReader& sequence, size_t index)
{
    const std::optional<double> time = sequence.timestamp(index);
    return time ? *time : double(index);
}

TrackedFrameFusion::TrackedFrameFusion(const SequenceReader& sequence, const Scene& scene, TsdfIntegrator& integrator,
                                       const TrackingParams& params, bool strict)
    : mSequence(sequence), mIntegrator(integrator), mParams(params), mStrict(strict), mTracker(scene, params)
{
}

void TrackedFrameFusion::track(RgbdFrame& frame)
{
    if (!mTracker.started()) {
        mTracker.start(frame.cameraToWorld, frame.color);
        return;
    }
    mLastTracking = mTracker.track(frame.depth, frame.intrinsics, frame.color);
    const TrackingResult& r = *mLastTracking;
    mReport.trackingMs.push_back(r.modelViewMs + r.alignMs);
    spdlog::debug("{}: {} inliers ({:.0f} %), residual {:.2f} mm, {:.3f} m, {:.2f} deg, {} steps, model view {:.1f} ms, "
                  "ICP {:.1f} ms",
                  frame.name, r.inliers, 100.0 * r.inlierFraction, 1000.0 * r.residual, r.translation, r.rotationDegrees,
                  r.iterations, r.modelViewMs, r.alignMs);
    if (r.state == TrackingState::Lost) {
        ++mReport.lost;
        throw FrameError(fmt::format("{}: tracking lost: {}", frame.name, r.reason));
    }
    frame.cameraToWorld = r.cameraToWorld;
}

std::optional<RgbdFrame> TrackedFrameFusion::fuseFrame(size_t index, const FrameObserver& observe)
{
    try {
        RgbdFrame frame = mSequence.read(index);
        const cv::Mat clipped = internal::clipDepth(frame.depth, float(mParams.minDepth), float(mParams.maxDepth));
        if (internal::validDepthCount(clipped) == 0) {
            ++mReport.withoutDepth;
            throw FrameError(fmt::format("{}: no valid depth within {} to {} m", frame.name, mParams.minDepth, mParams.maxDepth));
        }
        track(frame);
        if (observe) observe(frame);
        const auto t0 = std::chrono::steady_clock::now();
        mIntegrator.integrate(frame);
        if (mTracker.readsModelColour()) mIntegrator.flush(); // the next frame's model view reads the colour grid
        mReport.integrationMs.push_back(millisecondsSince(t0));
        ++mReport.fused;
        mReport.trajectory.push_back({trajectoryTime(mSequence, index), frame.cameraToWorld});
        mReport.frameIndices.push_back(index);
        return frame;
    } catch (const FrameError& e) {
        skipDamagedFrame(e.what(), mStrict, mReport.skipped);
    }
    return std::nullopt;
}

TrackedFusionReport TrackedFrameFusion::finish()
{
    const auto t0 = std::chrono::steady_clock::now();
    mIntegrator.flush();
    mReport.flushMs = millisecondsSince(t0);
    return mReport;
}

TrackedFusionReport fuseSequenceTracked(const SequenceReader& sequence, const FrameRange& range, const Scene& scene,
                                        TsdfIntegrator& integrator, const TrackingParams& params, bool strict,
                                        const FusionProgress& progress, const FrameObserver& observe)
{
    const std::vector<size_t> frames = range.indices(sequence.size());
    if (frames.empty())
        throw InputError(fmt::format("--frames selects no frames (the sequence has {})", sequence.size()));
    TrackedFrameFusion fusion(sequence, scene, integrator, params, strict);
    for (size_t n = 0; n < frames.size(); ++n) {
        const bool fused = fusion.fuseFrame(frames[n], observe).has_value();
        if (progress) progress(n + 1, frames.size(), fused ? fusion.report().integrationMs.back() : -1.0);
    }
    return fusion.finish();
}

} // namespace vdbpaint
