#include "vdbpaint/label/StrokePlayer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/label/SegmentPaint.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <fmt/format.h>

#include <algorithm>

namespace vdbpaint {

namespace {
[[noreturn]] void fail(const Stroke& line, const std::string& problem)
{
    throw InputError(fmt::format("{}:{}: {}", line.source, line.line, problem));
}
} // namespace

StrokePlayer::StrokePlayer(Scene& scene, MeanFieldSolver& solver, EditHistory& history)
    : mScene(scene), mSolver(solver), mHistory(history)
{
}

StrokePlayer::~StrokePlayer() = default;

size_t StrokePlayer::apply(const Stroke& line)
{
    using K = Stroke::Kind;
    if (line.kind == K::Paint || line.kind == K::Erase || line.kind == K::Segments) return applyBrush(line);
    mDragView.reset(); // any other line ends a drag
    switch (line.kind) {
    case K::Drag:
        // Full resolution, without Q: only the depth decides what the brush may change.
        mDragView = std::make_unique<SurfaceView>(mScene, line.intrinsics, line.cameraToWorld, 1,
                                                  RayCastOptions{line.nearDepth, line.farDepth}, false);
        mDragRecorded = false;
        break;
    case K::Enclose: applyStroke(mScene, mSolver, line); break;
    case K::Labels: return applyLabels(line);
    case K::Undo:
        if (!mHistory.undo(mScene, mSolver)) fail(line, "undo with nothing to undo (is this the volume the session opened?)");
        return mHistory.nextRedo()->edit.changes.size();
    case K::Redo:
        if (!mHistory.redo(mScene, mSolver)) fail(line, "redo with nothing to redo (is this the volume the session opened?)");
        return mHistory.nextUndo()->edit.changes.size();
    case K::AddClass: addClass(line); break;
    case K::Save: mHistory.clear(); break;
    default: break; // solve, mode, open, quit
    }
    return 0;
}

size_t StrokePlayer::applyBrush(const Stroke& line)
{
    UserLabelEdit edit;
    if (line.kind == Stroke::Kind::Segments) {
        if (!mScene.segment) mScene.segment = segmentSurface(mScene, SegmentationParams{});
        edit = paintSegments(mScene, line.classId, line.segments);
        noteUserLabelEdit(mScene, mSolver, edit);
    }
    else
        edit = applyStroke(mScene, mSolver, line, mDragView ? mDragView->visibleVoxels(mScene) : VoxelFilter{});
    const size_t changed = edit.changes.size();
    // Outside a drag (a strokes file) every line is a step of its own.
    if (mHistory.record(std::move(edit), mDragView && mDragRecorded) && mDragView) mDragRecorded = true;
    return changed;
}

size_t StrokePlayer::applyLabels(const Stroke& line)
{
    if (!mScene.userLabel) mScene.userLabel = mScene.createLabelGrid("user_label");
    UserLabelEdit edit;
    const openvdb::Int32Grid::ConstAccessor now = mScene.userLabel->getConstAccessor();
    for (const Stroke::VoxelLabel& v : line.labels) {
        const openvdb::Coord ijk(v.ijk[0], v.ijk[1], v.ijk[2]);
        const int32_t before = now.getValue(ijk);
        if (before != v.label) edit.changes.push_back({ijk, before, v.label});
    }
    edit.sortChanges();
    redo(mScene, edit);
    noteUserLabelEdit(mScene, mSolver, edit);
    return edit.changes.size();
}

void StrokePlayer::addClass(const Stroke& line)
{
    if (const ClassInfo* known = mScene.classes.find(line.classId)) {
        if (known->name != line.text)
            fail(line, fmt::format("class {} is '{}' in the volume's class table, not '{}'", line.classId, known->name, line.text));
        return;
    }
    mScene.classes.insert(ClassInfo{line.classId, line.text, line.color}, fmt::format("{}:{}", line.source, line.line));
}

} // namespace vdbpaint
