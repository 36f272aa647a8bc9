#pragma once
// The viewer's sequence replay: an RGB-D sequence fused into the painted scene a frame at a time,
// so strokes land on a volume that grows while it plays. Frames are fused at the sequence's poses
// or, with tracking, at the poses tracked against the model (track/TrackedFusion.h, the loop of
// `fuse --track`, so both give the same poses and volume for the same frames).
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/session/PaintSession.h"
#include "vdbpaint/track/TrackedFusion.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint::viewer {

class SequencePlayer {
public:
    /// Opens @a dir and selects the frames of @a frames (FIRST:LAST:STEP).
    /// @throw InputError when the sequence cannot be opened or the range selects no frame.
    SequencePlayer(const std::filesystem::path& dir, const SequenceOptions& options, const std::string& frames);
    ~SequencePlayer();

    const SequenceReader& reader() const { return *mReader; }
    /// Fusion writes into @a session's scene from now on, at the sequence's poses or, given
    /// @a tracking, at the tracked ones. @throw InputError for inconsistent tracking parameters.
    void attach(PaintSession& session, const FusionParams& params, const std::optional<TrackingParams>& tracking);
    /// Reads the next selected frame and fuses it, the session's workers paused meanwhile. A
    /// frame that cannot be used (damaged; with tracking, also without valid depth or lost) is
    /// not fused: false, with a warning, and skipped() ends with "file: reason".
    bool fuseNext();

    bool finished() const { return mNext >= mFrames.size(); }
    size_t framesPlayed() const { return mNext; }
    size_t frameCount() const { return mFrames.size(); }
    /// The last frame fused (its image and camera at its fused pose), null before the first.
    const RgbdFrame* lastInput() const { return mLastInput ? &*mLastInput : nullptr; }
    /// The tracking, null when frames are fused at the sequence's poses.
    const TrackedFrameFusion* tracking() const { return mTracking.get(); }
    /// "file: reason" of each frame not fused.
    const std::vector<std::string>& skipped() const { return mTracking ? mTracking->report().skipped : mSkipped; }
    /// The pose of each fused frame (time: trajectoryTime()).
    const Trajectory& trajectory() const { return mTracking ? mTracking->report().trajectory : mTrajectory; }

private:
    std::optional<RgbdFrame> fuseAtSequencePose(size_t index);

    std::unique_ptr<SequenceReader> mReader;
    std::vector<size_t> mFrames;
    size_t mNext = 0;
    PaintSession* mSession = nullptr;
    std::unique_ptr<TsdfIntegrator> mIntegrator;
    std::unique_ptr<TrackedFrameFusion> mTracking;
    std::optional<RgbdFrame> mLastInput;
    std::vector<std::string> mSkipped; ///< at the sequence's poses
    Trajectory mTrajectory;            ///< at the sequence's poses
};

} // namespace vdbpaint::viewer
