#pragma once
/// @file TrackedFusion.h
/// @brief Fusing a sequence while tracking the camera against the model (FrameTracker.h).
///
/// @code
/// TrackedFrameFusion fusion(sequence, scene, integrator, TrackingParams{}, strict);
/// for (size_t index : frames)
///     if (std::optional<RgbdFrame> fused = fusion.fuseFrame(index)) { /* fused at fused->cameraToWorld */ }
/// TrackedFusionReport report = fusion.finish();   // flushes the integrator
/// @endcode
///
/// The first usable frame starts the model at its pose (the identity in a sequence without
/// poses, so the world is that camera's frame), and every later frame is tracked, then fused at
/// the tracked pose. Frames that cannot be used are skipped with a warning naming the file:
/// a damaged frame (FrameError), a frame without valid depth in the tracked range (a sequence
/// may start with such frames: the next good one starts the model), and a frame the tracker
/// loses, which is never integrated. With @c strict the first of these is a FrameError.
/// fuseSequenceTracked (the CLI's `fuse --track`) and the viewer's replay, a frame at a time,
/// both run TrackedFrameFusion: the same frames give the same poses and the same volume.

#include "vdbpaint/fusion/SequenceFusion.h"
#include "vdbpaint/track/FrameTracker.h"
#include "vdbpaint/track/Trajectory.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

struct TrackedFusionReport {
    size_t fused = 0;                   ///< frames integrated (the first included)
    size_t lost = 0;                    ///< frames the tracker lost (not integrated)
    size_t withoutDepth = 0;            ///< frames without valid depth (skipped)
    std::vector<std::string> skipped;   ///< "file: reason" of each frame not integrated
    Trajectory trajectory;              ///< pose of each fused frame; time = trajectoryTime()
    std::vector<size_t> frameIndices;   ///< sequence index of each fused frame
    std::vector<double> trackingMs;     ///< per tracked frame: model view, pyramids and ICP
    std::vector<double> integrationMs;  ///< per fused frame
    double flushMs = 0.0;
    static double median(std::vector<double> values);
};

/// The time a trajectory lists frame @a index of @a sequence at: its timestamp (TUM), else the index.
double trajectoryTime(const SequenceReader& sequence, size_t index);

/// Tracks and fuses the frames of a sequence one at a time, in the order they are given.
class TrackedFrameFusion {
public:
    /// Fuses into @a scene through @a integrator (which writes to @a scene); both must outlive this.
    /// @throw InputError for inconsistent @a params (FrameTracker).
    TrackedFrameFusion(const SequenceReader& sequence, const Scene& scene, TsdfIntegrator& integrator,
                       const TrackingParams& params, bool strict);

    /// Reads frame @a index, tracks it (or starts the model with it) and integrates it at the
    /// tracked pose, after @a observe has seen it. Returns the fused frame at that pose; nullopt
    /// when it was skipped (counted in report(), its "file: reason" last in report().skipped).
    /// @throw FrameError instead of skipping when strict.
    std::optional<RgbdFrame> fuseFrame(size_t index, const FrameObserver& observe = {});

    const TrackedFusionReport& report() const { return mReport; }
    /// Whether a frame has started the model.
    bool started() const { return mTracker.started(); }
    /// The tracker's answer for the last frame it tracked (lost or not); nullopt until a frame
    /// after the first has been tracked.
    const std::optional<TrackingResult>& lastTracking() const { return mLastTracking; }

    /// Flushes the integrator (timed as flushMs) and returns the report.
    TrackedFusionReport finish();

private:
    /// Sets @a frame's pose: the first frame's own, else the tracked one. @throw FrameError when lost.
    void track(RgbdFrame& frame);

    const SequenceReader& mSequence;
    TsdfIntegrator& mIntegrator;
    TrackingParams mParams;
    bool mStrict;
    FrameTracker mTracker;
    std::optional<TrackingResult> mLastTracking;
    TrackedFusionReport mReport;
};

/// Fuses @a range of @a sequence into @a scene through @a integrator (which writes to @a scene).
/// @throw FrameError for the first frame not integrated when @a strict; InputError when @a range
///        selects no frame.
TrackedFusionReport fuseSequenceTracked(const SequenceReader& sequence, const FrameRange& range, const Scene& scene,
                                        TsdfIntegrator& integrator, const TrackingParams& params, bool strict,
                                        const FusionProgress& progress = {}, const FrameObserver& observe = {});

} // namespace vdbpaint
