#pragma once
/// @file EditHistory.h
/// @brief Undo and redo of user-label edits, as a painting session and a replayed session log
/// keep them (PaintSession, StrokePlayer).
///
/// @code
/// EditHistory history;
/// history.record(applyStroke(scene, solver, stroke), false); // a new step; joinLast: the same drag
/// history.undo(scene, solver);                                // restores what it changed
/// history.markSaved();                                        // the steps so far are in the saved file
/// @endcode

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/label/UserLabels.h"

#include <vector>

namespace vdbpaint {

class EditHistory {
public:
    /// One undo step, and whether it was recorded before the last markSaved().
    struct Step {
        UserLabelEdit edit;
        bool saved = false;
    };

    /// Records @a edit as a new undo step, or (@a joinLast, when a step exists) as part of the
    /// last one: the segments of one brush drag undo together. Clears the redo list. Returns
    /// false, recording nothing, when the edit is empty.
    bool record(UserLabelEdit edit, bool joinLast);
    /// Undoes the last step in the user labels and in what @a solver propagated from them / redoes
    /// the last undone one; false when there is none.
    bool undo(Scene& scene, MeanFieldSolver& solver);
    bool redo(Scene& scene, MeanFieldSolver& solver);
    /// The step undo() / redo() would move; nullptr when there is none.
    const Step* nextUndo() const { return mUndo.empty() ? nullptr : &mUndo.back(); }
    const Step* nextRedo() const { return mRedo.empty() ? nullptr : &mRedo.back(); }
    size_t undoCount() const { return mUndo.size(); }
    size_t redoCount() const { return mRedo.size(); }
    /// Marks every step as saved (Step::saved).
    void markSaved();
    /// Forgets every step.
    void clear();

private:
    /// Moves the last step of @a from to @a to, redoing it (@a forward) or undoing it.
    bool move(Scene& scene, MeanFieldSolver& solver, std::vector<Step>& from, std::vector<Step>& to, bool forward);

    std::vector<Step> mUndo, mRedo;
};

} // namespace vdbpaint
