#pragma once
/// @file TrackedFusion.h
/// @brief Fusing a sequence while tracking the camera against the model (FrameTracker.h).
///
/// The first usable frame starts the model at its pose (the identity in a sequence without
/// poses, so the world is that camera's frame), and every later frame is tracked, then fused at
/// the tracked pose. Frames that cannot be used are skipped with a warning naming the file:
/// a damaged frame (FrameError), a frame without valid depth in the tracked range (a sequence
/// may start with such frames: the next good one starts the model), and a frame the tracker
/// loses, which is never integrated. With @c strict the first of these is a FrameError.

#include "vdbpaint/fusion/SequenceFusion.h"
#include "vdbpaint/track/FrameTracker.h"
#include "vdbpaint/track/Trajectory.h"

#include <cstddef>
#include <string>
#include <vector>

namespace vdbpaint {

struct TrackedFusionReport {
    size_t fused = 0;                   ///< frames integrated (the first included)
    size_t lost = 0;                    ///< frames the tracker lost (not integrated)
    size_t withoutDepth = 0;            ///< frames without valid depth (skipped)
    std::vector<std::string> skipped;   ///< "file: reason" of each frame not integrated
    Trajectory trajectory;              ///< pose of each fused frame; time = timestamp, else the frame index
    std::vector<size_t> frameIndices;   ///< sequence index of each fused frame
    std::vector<double> trackingMs;     ///< per tracked frame: ray cast, pyramids and ICP
    std::vector<double> integrationMs;  ///< per fused frame
    double flushMs = 0.0;
    static double median(std::vector<double> values);
};

/// Fuses @a range of @a sequence into @a scene through @a integrator (which writes to @a scene).
/// @throw FrameError for the first frame not integrated when @a strict; InputError when @a range
///        selects no frame.
TrackedFusionReport fuseSequenceTracked(const SequenceReader& sequence, const FrameRange& range, const Scene& scene,
                                        TsdfIntegrator& integrator, const TrackingParams& params, bool strict,
                                        const FusionProgress& progress = {}, const FrameObserver& observe = {});

} // namespace vdbpaint
