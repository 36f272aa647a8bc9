#include "vdbpaint/label/Labeling.h"

#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/label/Enclose.h"
#include "vdbpaint/label/StrokePlayer.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <algorithm>
#include <chrono>
#include <vector>

namespace vdbpaint {

namespace {
/// Classes that lose user-labelled voxels when @a edit goes from "before" to "after" (or back).
std::vector<int> classesLosingLabels(const UserLabelEdit& edit, bool forward)
{
    std::vector<int> classes;
    for (const auto& c : edit.changes) {
        const int lost = forward ? c.before : c.after, gained = forward ? c.after : c.before;
        if (lost > 0 && lost != gained) classes.push_back(lost);
    }
    std::sort(classes.begin(), classes.end());
    classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
    return classes;
}

/// Whether @a edit paints a voxel that mean-field gave another class (Q's MPM).
bool overrulesPropagation(const Scene& scene, const UserLabelEdit& edit)
{
    if (!scene.labelQ) return false;
    const openvdb::Int64Grid::ConstAccessor q = scene.labelQ->getConstAccessor();
    return std::any_of(edit.changes.begin(), edit.changes.end(), [&](const UserLabelEdit::Change& c) {
        const int top = ClassDistribution::unpack(q.getValue(c.ijk)).top();
        return c.after > 0 && c.after != c.before && top > 0 && top != c.after;
    });
}
} // namespace

void undoStroke(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit)
{
    undo(scene, edit);
    solver.noteUserLabelsChanged();
    solver.forgetClasses(classesLosingLabels(edit, false));
    solver.markDirty(edit.bounds());
}

void redoStroke(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit)
{
    redo(scene, edit);
    noteUserLabelEdit(scene, solver, edit);
}

UserLabelEdit applyStroke(Scene& scene, MeanFieldSolver& solver, const Stroke& stroke, const VoxelFilter& keep)
{
    UserLabelEdit edit;
    switch (stroke.kind) {
    case Stroke::Kind::Paint: edit = paintUserLabels(scene, stroke.classId, stroke.radius, stroke.points, keep); break;
    case Stroke::Kind::Erase: edit = eraseUserLabels(scene, stroke.radius, stroke.points, keep); break;
    case Stroke::Kind::Enclose: solver.addUnarySource(encloseUnary(scene, stroke)); break;
    default: break; // a solve marker for replayStrokes; session-log lines are StrokePlayer's
    }
    noteUserLabelEdit(scene, solver, edit);
    return edit;
}

void noteUserLabelEdit(Scene& scene, MeanFieldSolver& solver, const UserLabelEdit& edit)
{
    std::vector<int> forget = classesLosingLabels(edit, true);
    // A correction: propagated labels support themselves, so the regions grown before it would
    // keep what they hold. All are re-grown from the user labels instead, which then compete as
    // if painted together, whatever their order.
    if (overrulesPropagation(scene, edit))
        for (const ClassInfo& c : scene.classes.classes())
            if (c.id > 0) forget.push_back(c.id);
    std::sort(forget.begin(), forget.end());
    forget.erase(std::unique(forget.begin(), forget.end()), forget.end());
    if (!edit.changes.empty()) solver.noteUserLabelsChanged();
    solver.forgetClasses(forget);
    solver.markDirty(edit.bounds());
}

ConvergenceStats solveToConvergence(MeanFieldSolver& solver, int maxIterations,
                                    const std::function<void(int, const MeanFieldStepStats&)>& onStep)
{
    ConvergenceStats result;
    std::vector<double> ms;
    while (result.iterations < maxIterations) {
        const auto start = std::chrono::steady_clock::now();
        const MeanFieldStepStats step = solver.step();
        ms.push_back(millisecondsSince(start));
        ++result.iterations;
        result.lastChangedLabels = step.changedLabels;
        if (onStep) onStep(result.iterations, step);
        if (step.changedLabels == 0 && step.largestChange <= solver.params().tolerance) {
            result.converged = true;
            break;
        }
    }
    if (!ms.empty()) {
        std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
        result.msPerIteration = ms[ms.size() / 2];
    }
    return result;
}

ReplayStats replayStrokes(Scene& scene, MeanFieldSolver& solver, const std::vector<Stroke>& strokes, int maxIterations,
                          const std::function<void(int, const MeanFieldStepStats&)>& onStep)
{
    ReplayStats stats;
    EditHistory history;
    StrokePlayer player(scene, solver, history);
    for (const Stroke& s : strokes) {
        if (s.kind == Stroke::Kind::Solve) stats.solves.push_back(solveToConvergence(solver, maxIterations, onStep));
        else stats.changedVoxels += player.apply(s);
    }
    if (strokes.empty() || strokes.back().kind != Stroke::Kind::Solve)
        stats.solves.push_back(solveToConvergence(solver, maxIterations, onStep));
    return stats;
}

} // namespace vdbpaint
