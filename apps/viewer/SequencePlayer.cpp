#include "viewer/SequencePlayer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/SequenceFusion.h"

#include <fmt/format.h>

namespace vdbpaint::viewer {

SequencePlayer::SequencePlayer(const std::filesystem::path& dir, const SequenceOptions& options, const std::string& frames)
    : mReader(openSequence(dir, options)), mFrames(parseFrameRange(frames).indices(mReader->size()))
{
    if (mFrames.empty()) throw InputError(fmt::format("{}: --frames selects no frame", dir.string()));
}

SequencePlayer::~SequencePlayer() = default;

void SequencePlayer::attach(PaintSession& session, const FusionParams& params, const std::optional<TrackingParams>& tracking)
{
    mSession = &session;
    mIntegrator = std::make_unique<TsdfIntegrator>(session.scene(), params);
    // The viewer applies its own --strict (the replay stops): here a frame is always skipped.
    if (tracking) mTracking = std::make_unique<TrackedFrameFusion>(*mReader, session.scene(), *mIntegrator, *tracking, false);
}

std::optional<RgbdFrame> SequencePlayer::fuseAtSequencePose(size_t index)
{
    try {
        RgbdFrame frame = mReader->read(index);
        mIntegrator->integrate(frame);
        mTrajectory.push_back({trajectoryTime(*mReader, index), frame.cameraToWorld});
        return frame;
    }
    catch (const FrameError& e) {
        skipDamagedFrame(e.what(), false, mSkipped);
    }
    return std::nullopt;
}

bool SequencePlayer::fuseNext()
{
    const size_t index = mFrames[mNext++];
    mSession->pauseWorkers();
    std::optional<RgbdFrame> fused;
    try {
        fused = mTracking ? mTracking->fuseFrame(index) : fuseAtSequencePose(index);
        if (fused) mIntegrator->flush(); // the view and the painting read weights and colours
    }
    catch (...) {
        mSession->resumeWorkers(false);
        throw;
    }
    mSession->resumeWorkers(fused.has_value());
    if (!fused) return false;
    mLastInput = std::move(fused);
    return true;
}

} // namespace vdbpaint::viewer
