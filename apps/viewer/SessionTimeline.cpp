// The session log (every edit appended beside the volume as it happens), recovery from it after a
// crash, and --replay: a session log played back event by event, with a timeline along the
// bottom of the window.
#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <vtkActor2D.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>

namespace vdbpaint::viewer {

namespace {

/// The timeline: its margin at each side and its height above the bottom, display pixels.
constexpr int kTimelineMargin = 12, kTimelineY = 16;
/// A click this close above the bottom (display pixels) seeks on the timeline.
constexpr int kTimelineReach = 40;
constexpr double kSlowest = 0.125, kFastest = 16.0;

/// The drag line of a brush drag seen through @a view: the camera its paint and erase lines are
/// limited to.
Stroke dragLine(const SurfaceView& view)
{
    Stroke drag;
    drag.kind = Stroke::Kind::Drag;
    drag.cameraToWorld = view.cameraToWorld();
    drag.intrinsics = view.camera();
    drag.nearDepth = view.range().minDepth;
    drag.farDepth = view.range().maxDepth;
    return drag;
}

} // namespace

// --- the session log ----------------------------------------------------------------------------

bool Viewer::openSessionLog()
{
    const std::filesystem::path file = SessionLog::pathFor(mOptions.scene);
    SessionRecovery found;
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) {
        try {
            found = planRecovery(readStrokeLines(file, mSession->scene().classes), mOptions.scene);
        } catch (const InputError& e) {
            spdlog::warn("{}", e.what());
        }
    }
    const size_t recovered = recover(found.replay);
    // A line that could not be replayed, and those after it, are not carried on.
    found.carried.resize(found.carried.size() - (found.replay.size() - recovered));
    try {
        mLog = std::make_unique<SessionLog>(file, mOptions.scene, found.carried);
    } catch (const InputError& e) {
        spdlog::warn("{}: no session log is kept, a crash would lose the unsaved strokes", e.what());
    }
    const std::string damage = found.error.empty() ? "" : fmt::format("; the log is damaged at {}, the lines before it count", found.error);
    if (recovered > 0 || !damage.empty())
        message(fmt::format("recovered {} unsaved lines of {}: the last session ended without saving them (ctrl+s saves){}", recovered,
                            file.filename().string(), damage));
    return recovered > 0;
}

size_t Viewer::recover(const std::vector<Stroke>& lines)
{
    size_t applied = 0;
    for (const Stroke& line : lines) {
        try {
            mSession->replay(line);
        } catch (const InputError& e) {
            spdlog::warn("{}: not recovered (nor the lines after it)", e.what());
            break;
        }
        ++applied;
    }
    return applied;
}

void Viewer::logEvent(const Stroke& line)
{
    mDragLogged = false;
    if (!mLog) return;
    if (mLog->append(line)) return;
    // A log with a gap would replay wrongly: it stops at the first failed line.
    message(fmt::format("{}; the session log stops here (save to keep the strokes)", mLog->failure()));
    mLog.reset();
}

void Viewer::logBrush(const Stroke& line)
{
    if (!mLog) return;
    if (!continuesLoggedDrag()) {
        const Stroke drag = dragLine(*mView);
        logEvent(drag);
        mLoggedDrag = formatStroke(drag);
    }
    logEvent(line);
    mDragLogged = mLog != nullptr;
}

bool Viewer::continuesLoggedDrag() const
{
    return !mLog || (mDragLogged && mView && formatStroke(dragLine(*mView)) == mLoggedDrag);
}

void Viewer::logClassAdded(int id)
{
    const ClassInfo* info = mSession->scene().classes.find(id);
    if (!info) return;
    Stroke line;
    line.kind = Stroke::Kind::AddClass;
    line.classId = id;
    line.text = info->name;
    line.color = info->color;
    logEvent(line);
}

void Viewer::endSessionLog()
{
    if (mSaveError) return; // the strokes may be in no file: the next session recovers them
    Stroke quit;
    quit.kind = Stroke::Kind::Quit;
    logEvent(quit);
}

void Viewer::undoOrRedo(bool redo)
{
    if (mReplay) return message("replay: undo and redo are the session log's");
    // A step from before the last save is logged as the labels it sets: a recovery starts from
    // the save, without that step.
    const EditHistory::Step* step = redo ? mSession->history().nextRedo() : mSession->history().nextUndo();
    Stroke line;
    line.kind = redo ? Stroke::Kind::Redo : Stroke::Kind::Undo;
    if (step && step->saved) {
        line.kind = Stroke::Kind::Labels;
        for (const UserLabelEdit::Change& c : step->edit.changes)
            line.labels.push_back({{c.ijk.x(), c.ijk.y(), c.ijk.z()}, redo ? c.after : c.before});
    }
    const bool moved = redo ? mSession->redo() : mSession->undo();
    if (moved) logEvent(line);
    message(moved ? (redo ? "redone" : "undone") : (redo ? "nothing to redo" : "nothing to undo"));
    labelsChanged();
}

// --- replay -------------------------------------------------------------------------------------

void Viewer::openReplay()
{
    StrokeLines lines = readStrokeLines(mOptions.replay, mSession->scene().classes);
    const size_t count = lines.strokes.size();
    mReplay = std::make_unique<SessionReplay>(*mSession, std::move(lines.strokes));
    if (!lines.error.empty()) return message(fmt::format("{}; replaying the {} lines before it", lines.error, count));
    message(fmt::format("replay of {}: {} events (space plays, Left/Right steps, Home/End, < > speed, click the timeline)",
                        mOptions.replay.filename().string(), mReplay->eventCount()));
}

void Viewer::stepReplay(int events)
{
    if (!mReplay) return;
    mReplayPlaying = false;
    mReplay->step(events);
    labelsChanged();
}

void Viewer::seekReplay(size_t event)
{
    if (!mReplay) return;
    mReplayPlaying = false;
    mReplay->seek(event);
    labelsChanged();
}

void Viewer::seekReplayAt(int x, int y)
{
    if (y > kTimelineReach) return message("replay: click the timeline at the bottom to seek (painting is off)");
    const int width = mWindow->GetSize()[0];
    const double at = std::clamp(double(x - kTimelineMargin) / std::max(1, width - 2 * kTimelineMargin), 0.0, 1.0);
    const double t = at * mReplay->duration();
    size_t event = 0;
    while (event < mReplay->eventCount() && mReplay->eventTime(event) <= t) ++event;
    seekReplay(event);
}

void Viewer::playReplay()
{
    const Clock::time_point now = Clock::now();
    const double seconds = std::chrono::duration<double>(now - mReplayTick).count();
    mReplayTick = now;
    if (mReplay->advance(seconds * mReplaySpeed)) labelsChanged();
    if (!mReplay->atEnd()) return;
    mReplayPlaying = false;
    message("end of the replay");
}

void Viewer::toggleReplayPlaying()
{
    if (mReplay->atEnd()) mReplay->seek(0);
    mReplayPlaying = !mReplayPlaying;
    mReplayTick = Clock::now();
    mTextDirty = true;
}

void Viewer::changeReplaySpeed(double factor)
{
    if (!mReplay) return;
    mReplaySpeed = std::clamp(mReplaySpeed * factor, kSlowest, kFastest);
    message(fmt::format("replay speed x{}", mReplaySpeed));
}

std::string Viewer::replayStatus() const
{
    const size_t k = mReplay->position();
    std::string status = fmt::format("replay: event {} / {}{} | {:.1f} / {:.1f} s | {} x{}", k, mReplay->eventCount(),
                                     k > 0 ? ": " + mReplay->describe(k - 1) : std::string(), mReplay->time(), mReplay->duration(),
                                     mReplayPlaying ? "playing" : "paused", mReplaySpeed);
    if (!mReplay->error().empty()) status += "\nreplay stopped before " + mReplay->error();
    return status;
}

// --- the timeline -------------------------------------------------------------------------------

void Viewer::buildTimeline()
{
    mTimeline = vtkSmartPointer<vtkPolyData>::New();
    vtkNew<vtkPolyDataMapper2D> mapper;
    mapper->SetInputData(mTimeline);
    mapper->SetScalarModeToUseCellData();
    mTimelineActor = vtkSmartPointer<vtkActor2D>::New();
    mTimelineActor->SetMapper(mapper);
    mTimelineActor->GetProperty()->SetLineWidth(2.0);
    mOverlay->AddActor2D(mTimelineActor);
}

/// A line along the bottom; a tick per event at its time (class colours; those still to come
/// dimmed) and a taller marker at the replay's clock.
void Viewer::updateTimeline()
{
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> lines;
    vtkNew<vtkUnsignedCharArray> colours;
    colours->SetNumberOfComponents(3);
    const double width = std::max(1, mWindow->GetSize()[0] - 2 * kTimelineMargin), duration = std::max(1e-9, mReplay->duration());
    const auto segment = [&](double x, int y0, int y1, std::array<uint8_t, 3> c) {
        const vtkIdType ids[2] = {points->InsertNextPoint(x, y0, 0), points->InsertNextPoint(x, y1, 0)};
        lines->InsertNextCell(2, ids);
        colours->InsertNextTypedTuple(c.data());
    };
    const vtkIdType ends[2] = {points->InsertNextPoint(kTimelineMargin, kTimelineY, 0),
                               points->InsertNextPoint(kTimelineMargin + width, kTimelineY, 0)};
    lines->InsertNextCell(2, ends);
    colours->InsertNextTypedTuple(std::array<uint8_t, 3>{110, 110, 110}.data());
    const size_t done = mReplay->position();
    for (size_t e = 0; e < mReplay->eventCount(); ++e) {
        const Stroke& line = mReplay->eventLine(e);
        std::array<uint8_t, 3> c = line.classId > 0 ? mSession->scene().classes.colorOf(line.classId) : std::array<uint8_t, 3>{200, 200, 200};
        if (e >= done)
            for (uint8_t& v : c) v = uint8_t(v * 2 / 5);
        segment(kTimelineMargin + width * mReplay->eventTime(e) / duration, kTimelineY - 5, kTimelineY + 5, c);
    }
    segment(kTimelineMargin + width * std::min(1.0, mReplay->time() / duration), kTimelineY - 10, kTimelineY + 10, {255, 220, 30});
    mTimeline->SetPoints(points);
    mTimeline->SetLines(lines);
    mTimeline->GetCellData()->SetScalars(colours);
    mTimeline->Modified();
}

} // namespace vdbpaint::viewer
