#include "vdbpaint/label/EditHistory.h"

#include "vdbpaint/label/Labeling.h"

#include <algorithm>

namespace vdbpaint {

bool EditHistory::record(UserLabelEdit edit, bool joinLast)
{
    if (edit.changes.empty()) return false;
    if (joinLast && !mUndo.empty()) {
        // Segments of one drag paint one class (or erase), so no voxel changes twice.
        UserLabelEdit& last = mUndo.back().edit;
        last.changes.insert(last.changes.end(), edit.changes.begin(), edit.changes.end());
        last.sortChanges();
    }
    else
        mUndo.push_back(Step{std::move(edit), false});
    mRedo.clear();
    return true;
}

bool EditHistory::undo(Scene& scene, MeanFieldSolver& solver) { return move(scene, solver, mUndo, mRedo, false); }

bool EditHistory::redo(Scene& scene, MeanFieldSolver& solver) { return move(scene, solver, mRedo, mUndo, true); }

bool EditHistory::move(Scene& scene, MeanFieldSolver& solver, std::vector<Step>& from, std::vector<Step>& to, bool forward)
{
    if (from.empty()) return false;
    (forward ? redoStroke : undoStroke)(scene, solver, from.back().edit);
    to.push_back(std::move(from.back()));
    from.pop_back();
    return true;
}

void EditHistory::markSaved()
{
    for (Step& s : mUndo) s.saved = true;
    for (Step& s : mRedo) s.saved = true;
}

void EditHistory::clear()
{
    mUndo.clear();
    mRedo.clear();
}

} // namespace vdbpaint
