#pragma once
/// @file StrokePlayer.h
/// @brief Applies the lines of a strokes file or session log (StrokeFile.h) one at a time, with
/// the state a session log needs: the current brush drag (the camera its paint and erase lines
/// are limited to, and whether it recorded an undo step yet) and the undo history.
///
/// @code
/// EditHistory history;
/// StrokePlayer player(scene, solver, history);
/// for (const Stroke& line : readStrokeFile(log, scene.classes)) player.apply(line);
/// @endcode
///
/// Replaying a viewer's session log from the volume it opened reproduces its user labels voxel
/// for voxel: a drag line casts the view the viewer painted through (SurfaceView, full
/// resolution), its segments join one undo step, undo and redo move the steps the viewer moved,
/// a save line ends the history (the viewer then logs older steps' undo as labels lines).

#include "vdbpaint/label/EditHistory.h"
#include "vdbpaint/label/StrokeFile.h"

#include <memory>

namespace vdbpaint {

class SurfaceView;

class StrokePlayer {
public:
    /// Plays on @a scene, @a solver and @a history, which must outlive the player.
    StrokePlayer(Scene& scene, MeanFieldSolver& solver, EditHistory& history);
    ~StrokePlayer();

    /// Applies @a line and returns how many user-label voxels it changed. Solve, mode, open and
    /// quit lines change nothing (replayStrokes solves at solve lines); a class line adds its
    /// class to scene.classes; a segments line makes the scene's segments (SegmentationParams{})
    /// when it has none. @throw InputError naming the line for an undo or redo with nothing to
    /// move, a class line that disagrees with the table, and as applyStroke does.
    size_t apply(const Stroke& line);

private:
    /// A paint, erase or segments line: inside a drag, limited to its view and joined to its step.
    size_t applyBrush(const Stroke& line);
    /// A labels line: sets the voxels' user labels, outside the history.
    size_t applyLabels(const Stroke& line);
    void addClass(const Stroke& line);

    Scene& mScene;
    MeanFieldSolver& mSolver;
    EditHistory& mHistory;
    std::unique_ptr<SurfaceView> mDragView; ///< the current drag's camera; null outside a drag
    bool mDragRecorded = false;             ///< the current drag recorded an undo step
};

} // namespace vdbpaint
