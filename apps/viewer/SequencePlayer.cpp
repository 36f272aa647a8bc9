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

void SequencePlayer::attach(PaintSession& session, const FusionParams& params)
{
    mSession = &session;
    mIntegrator = std::make_unique<TsdfIntegrator>(session.scene(), params);
}

void SequencePlayer::fuseNext()
{
    const size_t index = mFrames[mNext++];
    try {
        RgbdFrame input = mReader->read(index);
        mSession->pauseWorkers();
        mIntegrator->integrate(input);
        mIntegrator->flush(); // the view and the painting read weights and colours
        mSession->resumeWorkers(true);
        mLastInput = std::move(input);
    }
    catch (const FrameError&) {
        mSession->resumeWorkers(false);
        throw;
    }
}

} // namespace vdbpaint::viewer
