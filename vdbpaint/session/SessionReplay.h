#pragma once
/// @file SessionReplay.h
/// @brief A session log (or strokes file) played back on a PaintSession event by event: step,
/// seek anywhere on its timeline, or play at the pace it was recorded (`vdbpaint-viewer --replay`).
///
/// @code
/// SessionReplay replay(session, readStrokeLines(log, session.scene().classes).strokes);
/// replay.seek(3);              // the user labels as they were after the third event
/// replay.advance(0.016 * 2);   // playing at twice the recorded speed, one frame
/// @endcode
///
/// An event is what the user did at once: a brush drag (its drag line and the paint, erase or
/// segments lines after it), or any other line. The state after event k is the live session's
/// after it: the lines are applied through PaintSession::replay, as recovery applies them, and
/// seeking back starts again from the user labels and classes the session had when the replay
/// began. Lines without a time (a strokes file) are played a quarter of a second apart.

#include "vdbpaint/session/PaintSession.h"

#include <string>
#include <vector>

namespace vdbpaint {

class SessionReplay {
public:
    /// Plays @a lines on @a session (which must outlive it), from the session's state now.
    SessionReplay(PaintSession& session, std::vector<Stroke> lines);

    size_t eventCount() const { return mEventEnd.size(); }
    /// Events begun: after seek(k), k; while a drag plays, the drag counts.
    size_t position() const;
    /// Applies the events up to @a event (at most eventCount()); back: from the start again.
    void seek(size_t event);
    /// seek(position() + @a events), finishing a drag that is half played first.
    void step(int events);
    /// Plays @a seconds of recorded time on: applies the lines whose time has come. Returns
    /// whether it applied any. At the end it does nothing.
    bool advance(double seconds);
    bool atEnd() const { return mApplied == mLines.size(); }

    /// The recorded time of the replay's clock, and of the last line, seconds.
    double time() const { return mClock; }
    double duration() const { return mLines.empty() ? 0.0 : mTimes.back(); }
    /// The time of @a event's first line, seconds.
    double eventTime(size_t event) const { return mTimes[event == 0 ? 0 : mEventEnd[event - 1]]; }
    /// @a event's first line (a drag: its first brush line, which carries the class).
    const Stroke& eventLine(size_t event) const;
    /// "paint class 2 (chair)", "undo", "save out.vdb", ... for the status line.
    std::string describe(size_t event) const;
    /// A line that could not be applied ("<file>:<line>: <problem>"): the replay ends before it.
    const std::string& error() const { return mError; }

private:
    /// Applies line mApplied; on failure, ends the replay there (error()).
    void applyNext();
    void indexEvents();

    PaintSession& mSession;
    std::vector<Stroke> mLines;
    std::vector<double> mTimes;     ///< per line, seconds
    std::vector<size_t> mEventEnd;  ///< per event, the line after its last
    size_t mApplied = 0;            ///< lines applied
    double mClock = 0.0;
    openvdb::Int32Grid::Ptr mStartLabels;
    ClassTable mStartClasses;
    std::string mError;
};

} // namespace vdbpaint
