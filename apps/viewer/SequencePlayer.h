#pragma once
// The viewer's sequence replay: an RGB-D sequence fused into the painted scene a frame at a time,
// so strokes land on a volume that grows while it plays.
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/session/PaintSession.h"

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

    /// Fusion writes into @a session's scene from now on.
    void attach(PaintSession& session, const FusionParams& params);
    /// Reads the next selected frame and fuses it, the session's workers paused meanwhile.
    /// @throw FrameError when the frame is unusable: it is skipped, the next call reads the one after.
    void fuseNext();

    bool finished() const { return mNext >= mFrames.size(); }
    size_t framesPlayed() const { return mNext; }
    size_t frameCount() const { return mFrames.size(); }
    /// The last frame fused (its image and camera), null before the first.
    const RgbdFrame* lastInput() const { return mLastInput ? &*mLastInput : nullptr; }

private:
    std::unique_ptr<SequenceReader> mReader;
    std::vector<size_t> mFrames;
    size_t mNext = 0;
    PaintSession* mSession = nullptr;
    std::unique_ptr<TsdfIntegrator> mIntegrator;
    std::optional<RgbdFrame> mLastInput;
};

} // namespace vdbpaint::viewer
