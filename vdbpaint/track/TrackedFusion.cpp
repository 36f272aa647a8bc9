#include "vdbpaint/track/TrackedFusion.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/track/internal/PointMaps.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace vdbpaint {

namespace {

double elapsedMs(std::chrono::steady_clock::time_point since)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

/// Tracks @a frame (after the first) and sets its pose. @throw FrameError when the tracker lost it.
void trackFrame(FrameTracker& tracker, RgbdFrame& frame, TrackedFusionReport& report)
{
    if (!tracker.started()) {
        tracker.start(frame.cameraToWorld);
        return;
    }
    const TrackingResult r = tracker.track(frame.depth, frame.intrinsics);
    report.trackingMs.push_back(r.modelViewMs + r.alignMs);
    spdlog::debug("{}: {} inliers ({:.0f} %), residual {:.2f} mm, {:.3f} m, {:.2f} deg, {} steps, model view {:.1f} ms, "
                  "ICP {:.1f} ms",
                  frame.name, r.inliers, 100.0 * r.inlierFraction, 1000.0 * r.residual, r.translation, r.rotationDegrees,
                  r.iterations, r.modelViewMs, r.alignMs);
    if (r.state == TrackingState::Lost) {
        ++report.lost;
        throw FrameError(fmt::format("{}: tracking lost: {}", frame.name, r.reason));
    }
    frame.cameraToWorld = r.cameraToWorld;
}

} // namespace

double TrackedFusionReport::median(std::vector<double> values)
{
    if (values.empty()) return 0.0;
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
}

TrackedFusionReport fuseSequenceTracked(const SequenceReader& sequence, const FrameRange& range, const Scene& scene,
                                        TsdfIntegrator& integrator, const TrackingParams& params, bool strict,
                                        const FusionProgress& progress, const FrameObserver& observe)
{
    const std::vector<size_t> frames = range.indices(sequence.size());
    if (frames.empty())
        throw InputError(fmt::format("--frames selects no frames (the sequence has {})", sequence.size()));
    FrameTracker tracker(scene, params);
    TrackedFusionReport report;
    for (size_t n = 0; n < frames.size(); ++n) {
        double ms = -1.0;
        try {
            RgbdFrame frame = sequence.read(frames[n]);
            const cv::Mat clipped = internal::clipDepth(frame.depth, float(params.minDepth), float(params.maxDepth));
            if (internal::validDepthCount(clipped) == 0) {
                ++report.withoutDepth;
                throw FrameError(fmt::format("{}: no valid depth within {} to {} m", frame.name, params.minDepth, params.maxDepth));
            }
            trackFrame(tracker, frame, report);
            if (observe) observe(frame);
            const auto t0 = std::chrono::steady_clock::now();
            integrator.integrate(frame);
            ms = elapsedMs(t0);
            report.integrationMs.push_back(ms);
            ++report.fused;
            const std::optional<double> time = sequence.timestamp(frames[n]);
            report.trajectory.push_back({time ? *time : double(frames[n]), frame.cameraToWorld});
            report.frameIndices.push_back(frames[n]);
        } catch (const FrameError& e) {
            skipDamagedFrame(e.what(), strict, report.skipped);
        }
        if (progress) progress(n + 1, frames.size(), ms);
    }
    const auto t0 = std::chrono::steady_clock::now();
    integrator.flush();
    report.flushMs = elapsedMs(t0);
    return report;
}

} // namespace vdbpaint
