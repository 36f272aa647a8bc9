#pragma once
/// @file SequenceFusion.h
/// @brief Fusing a whole sequence: frame selection, damaged-frame policy, timings.
///
/// Each frame is read (the reader decodes its depth and colour side by side), then integrated;
/// integrationMs times the integration alone. At the end the integrator is flushed (its weights
/// and colours written to the scene's grids, once for the whole run), timed as flushMs.
/// A damaged frame (FrameError) is skipped and reported, or, when @c strict, rethrown; so is a
/// frame that updates no voxel (no valid depth within the fusion range), which changes nothing.

#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace vdbpaint {

/// Frames first, first+step, ... below last (last is exclusive, like Python's range).
struct FrameRange {
    size_t first = 0;
    size_t last = std::numeric_limits<size_t>::max();
    size_t step = 1;
    /// The indices within a sequence of @a size frames.
    std::vector<size_t> indices(size_t size) const;
};

/// Parses "FIRST:LAST:STEP", "FIRST:LAST" or "FIRST:" (to the end); empty = all frames.
/// @throw InputError naming --frames for malformed text or step 0.
FrameRange parseFrameRange(const std::string& text);

struct SequenceFusionReport {
    size_t fused = 0;
    std::vector<std::string> skipped;   ///< "file: reason" of each skipped frame
    size_t withoutDepth = 0;            ///< of them, frames that updated no voxel (no valid depth in range)
    std::vector<double> integrationMs;  ///< per fused frame, integration only (no reading)
    double flushMs = 0.0;               ///< TsdfIntegrator::flush() after the last frame
    double medianIntegrationMs() const;
};

/// Called after each frame: (frames done, frames total, integration ms of this frame or -1 if skipped).
using FusionProgress = std::function<void(size_t, size_t, double)>;
/// Called with each frame before it is integrated (e.g. to fuse its label images); a FrameError it
/// throws skips the frame like a damaged image.
using FrameObserver = std::function<void(const RgbdFrame&)>;

/// The damaged-frame policy of the fusion loops (this one and track/TrackedFusion.h): with
/// @a strict a FrameError saying that nothing is written; else a warning, and @a message kept in
/// @a skipped.
void skipDamagedFrame(const std::string& message, bool strict, std::vector<std::string>& skipped);

SequenceFusionReport fuseSequence(const SequenceReader& sequence, const FrameRange& range, TsdfIntegrator& integrator,
                                  bool strict, const FusionProgress& progress = {}, const FrameObserver& observe = {});

} // namespace vdbpaint
