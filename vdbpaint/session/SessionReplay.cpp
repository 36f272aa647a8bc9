#include "vdbpaint/session/SessionReplay.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <algorithm>

namespace vdbpaint {

namespace {

/// The pace of lines without a time, seconds apart.
constexpr double kUntimedSeconds = 0.25;
/// Longer pauses of the recording play as this long, seconds.
constexpr double kLongestPause = 2.0;

bool isBrush(const Stroke& line)
{
    return line.kind == Stroke::Kind::Paint || line.kind == Stroke::Kind::Erase || line.kind == Stroke::Kind::Segments;
}

} // namespace

SessionReplay::SessionReplay(PaintSession& session, std::vector<Stroke> lines)
    : mSession(session), mLines(std::move(lines)), mStartClasses(session.scene().classes)
{
    if (session.scene().userLabel) mStartLabels = session.scene().userLabel->deepCopy();
    double t = 0.0, recorded = 0.0;
    for (const Stroke& s : mLines) {
        const double gap = s.time >= 0 ? std::max(0.0, s.time - recorded) : kUntimedSeconds;
        if (s.time >= 0) recorded = std::max(recorded, s.time);
        t += std::min(gap, kLongestPause);
        mTimes.push_back(t);
    }
    indexEvents();
}

void SessionReplay::indexEvents()
{
    mEventEnd.clear();
    bool inDrag = false;
    for (size_t i = 0; i < mLines.size(); ++i) {
        if (inDrag && isBrush(mLines[i])) {
            mEventEnd.back() = i + 1; // the brush lines after a drag line are that drag
            continue;
        }
        inDrag = mLines[i].kind == Stroke::Kind::Drag;
        mEventEnd.push_back(i + 1);
    }
}

size_t SessionReplay::position() const
{
    if (mApplied == 0) return 0;
    return size_t(std::lower_bound(mEventEnd.begin(), mEventEnd.end(), mApplied) - mEventEnd.begin()) + 1;
}

void SessionReplay::seek(size_t event)
{
    event = std::min(event, eventCount());
    const size_t target = event == 0 ? 0 : mEventEnd[event - 1];
    if (target < mApplied) {
        mSession.resetUserLabels(mStartLabels.get(), mStartClasses);
        mApplied = 0;
    }
    while (mApplied < std::min(target, mLines.size())) applyNext();
    mClock = mApplied == 0 ? 0.0 : mTimes[mApplied - 1];
}

void SessionReplay::step(int events)
{
    const size_t begun = position();
    const bool whole = mApplied == 0 || mEventEnd[begun - 1] == mApplied;
    const long to = long(begun) + events - (events > 0 && !whole ? 1 : 0);
    seek(size_t(std::max(0L, to)));
}

bool SessionReplay::advance(double seconds)
{
    if (atEnd()) return false;
    mClock += seconds;
    bool applied = false;
    while (!atEnd() && mTimes[mApplied] <= mClock) {
        applyNext();
        applied = true;
    }
    return applied;
}

void SessionReplay::applyNext()
{
    try {
        mSession.replay(mLines[mApplied]);
        ++mApplied;
    } catch (const InputError& e) {
        mError = e.what();
        mLines.resize(mApplied);
        mTimes.resize(mApplied);
        indexEvents();
    }
}

const Stroke& SessionReplay::eventLine(size_t event) const
{
    const size_t first = event == 0 ? 0 : mEventEnd[event - 1];
    return mLines[first].kind == Stroke::Kind::Drag && first + 1 < mEventEnd[event] ? mLines[first + 1] : mLines[first];
}

std::string SessionReplay::describe(size_t event) const
{
    const Stroke& line = eventLine(event);
    const auto classText = [&] {
        const ClassInfo* c = mSession.scene().classes.find(line.classId);
        return fmt::format("class {} ({})", line.classId, c ? c->name : "?");
    };
    using K = Stroke::Kind;
    switch (line.kind) {
    case K::Paint: return "paint " + classText();
    case K::Segments: return "snap paint " + classText();
    case K::Enclose: return "enclose " + classText();
    case K::Erase: return "erase";
    case K::Labels: return fmt::format("labels restored at {} voxels", line.labels.size());
    case K::AddClass: return fmt::format("class {} '{}' added", line.classId, line.text);
    default: return formatStroke(line).substr(0, 60); // undo, redo, mode, open, save, quit, solve, an empty drag
    }
}

} // namespace vdbpaint
