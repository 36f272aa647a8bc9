#pragma once
/// @file SessionLog.h
/// @brief The viewer's session log: every edit appended as it happens, one line each, flushed at
/// once, so that a crash (even SIGKILL) loses nothing already painted; and what reopening the
/// volume recovers from it. The format (StrokeFile.h, docs/formats.md) is a superset of the
/// strokes format: `vdbpaint label volume.vdb --strokes volume.vdb.session` gives the session's
/// user labels.
///
/// @code
/// const SessionRecovery found = planRecovery(readStrokeLines(SessionLog::pathFor(file), classes), file);
/// for (const Stroke& line : found.replay) session.replay(line);             // what the crash lost
/// SessionLog log(SessionLog::pathFor(file), file, found.carried);           // goes on after them
/// log.append(stroke);                                                       // each edit
/// @endcode

#include "vdbpaint/label/StrokeFile.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

/// What a volume's session log holds for the next session on it.
struct SessionRecovery {
    /// The lines to replay on the volume (after the last save to it, else all): empty when the
    /// session ended (a quit line) or saved everything it did.
    std::vector<Stroke> replay;
    /// The lines a resumed log starts with (every readable line when there is something to
    /// replay, so that the log still replays from the volume first opened); else none.
    std::vector<Stroke> carried;
    std::string error; ///< the log's first bad line, "<file>:<line>: <problem>"; the lines before it count
};

/// The recovery of @a log (read with parseStrokeLines) for @a volume, the file being opened.
SessionRecovery planRecovery(const StrokeLines& log, const std::filesystem::path& volume);

class SessionLog {
public:
    /// "<volume>.session", beside it.
    static std::filesystem::path pathFor(const std::filesystem::path& volume);

    /// Starts the log at @a file, replacing what is there atomically: the header, the @a carried
    /// lines (with their times), then an `open` line naming @a volume. Later times go on from the
    /// last carried one. @throw InputError naming the file when it cannot be written.
    SessionLog(const std::filesystem::path& file, const std::filesystem::path& volume, const std::vector<Stroke>& carried = {});
    ~SessionLog();
    SessionLog(const SessionLog&) = delete;
    SessionLog& operator=(const SessionLog&) = delete;

    /// Appends @a line (formatStroke) after its time, `@<seconds>` since the log began, and
    /// flushes it. Returns false when the write failed (e.g. a full disk); the log is then
    /// incomplete, and failure() says why.
    bool append(const Stroke& line);
    /// Empty while every line was written; else the first failure.
    const std::string& failure() const { return mFailure; }

private:
    std::filesystem::path mFile;
    std::FILE* mOut = nullptr;
    double mOffset = 0.0; ///< seconds: the last carried line's time
    std::chrono::steady_clock::time_point mStart;
    std::string mFailure;
};

/// "@<seconds> <line>" as a session log writes it (no newline); without a time when negative.
std::string formatLogLine(const Stroke& line);

} // namespace vdbpaint
