#pragma once
/// @file Labeling.h
/// @brief Strokes applied to a scene and its solver, and mean-field run to convergence: what the
/// `label` command, the viewer and the tests share.

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/label/UserLabels.h"

#include <functional>
#include <vector>

namespace vdbpaint {

/// Applies @a stroke: paint and erase edit scene.userLabel (the returned edit undoes it) and mark
/// their neighbourhood dirty; enclose adds its unary source (eq. 7-8) to @a solver. A paint
/// stroke over voxels that mean-field gave another class is a correction: every propagated label
/// is forgotten (MeanFieldSolver::forgetClasses) and re-grown from the user labels, so the result
/// does not depend on the order of the strokes.
/// @a keep (optional) limits paint and erase to the voxels it accepts (see paintUserLabels). A solve
/// marker changes nothing (replayStrokes runs the solver there), nor do the other lines of a
/// session log (StrokePlayer applies them).
UserLabelEdit applyStroke(Scene& scene, MeanFieldSolver& solver, const Stroke& stroke, const VoxelFilter& keep = {});
/// Tells @a solver about @a edit, made to scene.userLabel by other means than a stroke (e.g.
/// paintSegments): forgets what the classes that lost user labels spread (and, for a correction,
/// every propagated label), and schedules the edit's neighbourhood, as applyStroke does for its
/// own edits.
void noteUserLabelEdit(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit);
/// Undoes / redoes a paint or erase edit in the user labels and in what the solver propagated
/// from them (classes that lose user labels are re-grown from the strokes that remain).
void undoStroke(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit);
void redoStroke(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit);

struct ConvergenceStats {
    int iterations = 0;
    double msPerIteration = 0.0; ///< median
    size_t lastChangedLabels = 0;
    bool converged = false;      ///< a step changed no MPM label and no Q_i(l) by more than the tolerance
};

/// Steps @a solver until it converges (see ConvergenceStats::converged), or @a maxIterations steps.
/// @a onStep (optional) sees each step's number and stats, e.g. for progress.
ConvergenceStats solveToConvergence(MeanFieldSolver& solver, int maxIterations,
                                    const std::function<void(int, const MeanFieldStepStats&)>& onStep = {});

struct ReplayStats {
    size_t changedVoxels = 0;              ///< user-label voxels the lines changed (each line's count, summed)
    std::vector<ConvergenceStats> solves;  ///< one per solve, in order
};

/// Applies @a strokes in order (StrokePlayer: a session log's drags, undo and redo too), solving to
/// convergence (at most @a maxIterations steps, @a onStep as above) at each solve marker and after
/// the last stroke unless the list ends with a marker: a list without markers (an empty one too)
/// is solved once, at the end. What `vdbpaint label` does with a strokes file, so that a simulated
/// session replays exactly, and with a viewer's session log, so that its user labels do.
/// @throw InputError naming the line where StrokePlayer::apply does.
ReplayStats replayStrokes(Scene& scene, MeanFieldSolver& solver, const std::vector<Stroke>& strokes, int maxIterations,
                          const std::function<void(int, const MeanFieldStepStats&)>& onStep = {});

} // namespace vdbpaint
