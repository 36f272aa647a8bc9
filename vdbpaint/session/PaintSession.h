#pragma once
/// @file PaintSession.h
/// @brief An interactive labelling session without a window: strokes with undo/redo, live
/// mean-field, background training and prediction, saving. The viewer is a thin shell around it,
/// and tests drive it directly.
///
/// @code
/// PaintSession session(Scene::load(file), SessionParams{});
/// session.applyStroke(stroke, view.visibleVoxels(session.scene()));  // a brush drag
/// session.setMode(SessionMode::Train);
/// while (...) { const TickReport r = session.tick(15.0); if (r.qChanged) redraw(); }
/// session.save(file);                                      // atomic; unsaved() is false after
/// @endcode
///
/// Modes (paper section 3): in every mode tick() runs mean-field steps (MeanFieldSolver::step,
/// adaptive: only leaves near a change) until its time budget is spent or nothing changes, so
/// strokes spread visibly over a few frames. Train: the labels (user strokes and what mean-field
/// spread) are snapshot when the mode starts and every @c labelRefreshSeconds after; a worker
/// thread draws class-balanced voxels from the snapshot (TrainingSampler), computes their
/// features (VoxelOrientedPatch) and a BackgroundTrainer updates the forest, one batch after the
/// other, while the caller keeps painting and rendering. Predict: the forest's latest snapshot
/// labels every band voxel not painted (predictBand, on a worker thread, against a copy of the
/// user labels); when it arrives its unaries replace the previous prediction's (eq. 9), Q is
/// blended with it (eq. 14) and mean-field smooths it over the next ticks. It runs again when
/// the scene's geometry changed (fusion) since.
///
/// Threads: the workers only read the scene's sdf and colour grids. Anything that writes them
/// (fusion) must call pauseWorkers() first.

#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/label/StrokePlayer.h"
#include "vdbpaint/learn/BackgroundTrainer.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/learn/TrainingSampler.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/session/SessionMode.h"

#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

struct SessionParams {
    MeanFieldParams meanField;
    ForestParams forest;               ///< trees, depth, reservoir of the forest trained live
    int perClass = 1000;               ///< training voxels per class per batch (the paper: 1000)
    double labelRefreshSeconds = 5.0;  ///< Train: how often the label snapshot is retaken
    float gamma = 0.5f;                ///< eq. (14): weight of Q against a new prediction
    float unaryWeight = 1.0f;          ///< scale of the forest unaries (eq. 9)
    std::optional<Eigen::Vector3f> up; ///< world up; estimated from the scene when absent
    int trainerThreads = 1;            ///< TBB threads of a forest update (leaves a core to rendering)
};

/// What a tick did.
struct TickReport {
    int steps = 0;               ///< mean-field steps run
    size_t leavesVisited = 0;    ///< leaves they computed
    double msPerStep = 0.0;      ///< their mean duration
    size_t changedLabels = 0;    ///< MPM labels changed by them
    bool qChanged = false;       ///< Q changed: redraw labels
    bool topologyChanged = false;///< Q gained or lost voxels: views must relink()
    std::string message;         ///< something the user should see ("prediction applied", ...)
};

class PaintSession {
public:
    /// Takes the scene (its classes must include every painted class). Builds the solver.
    PaintSession(Scene scene, const SessionParams& params);
    ~PaintSession();
    PaintSession(const PaintSession&) = delete;
    PaintSession& operator=(const PaintSession&) = delete;

    Scene& scene() { return mScene; }
    const Scene& scene() const { return mScene; }
    const MeanFieldSolver& solver() const { return *mSolver; }
    const SessionParams& params() const { return mParams; }

    /// Applies a paint, erase or enclose stroke (restricted to the voxels @a keep accepts) and
    /// records it for undo; clears the redo list. Returns false when it changed nothing (then it
    /// is not recorded). With @a extendLast the change joins the last recorded one, so that the
    /// segments of one brush drag undo together (the caller passes true once a segment of the
    /// drag was recorded). @throw InputError for a bad stroke (unknown class, radius <= 0).
    bool applyStroke(const Stroke& stroke, const VoxelFilter& keep = {}, bool extendLast = false);
    /// Runs @a edit, a change of the user labels made by other means than a stroke (e.g.
    /// paintSegments, on the scene it is given), tells the solver, and records it for undo as
    /// applyStroke does (@a extendLast too). Returns false when it changed nothing.
    /// @throw what @a edit throws (InputError for bad input).
    bool applyEdit(const std::function<UserLabelEdit(Scene&)>& edit, bool extendLast = false);
    /// Undoes the last recorded stroke / redoes the last undone one; false when there is none.
    /// Enclose strokes are not undoable (their unary source stays); undo skips past them.
    bool undo();
    bool redo();
    size_t undoCount() const { return mHistory.undoCount(); }
    size_t redoCount() const { return mHistory.redoCount(); }
    /// The undo steps, each saying whether it was recorded before the last save() (a session log
    /// writes the undo of such a step as the labels it restores).
    const EditHistory& history() const { return mHistory; }
    /// Adds a class named @a name (ClassTable::add); returns its id.
    int addClass(const std::string& name);

    /// Applies a line of a session log or strokes file (StrokePlayer): what recovering a session
    /// and replaying one do. Returns the user-label voxels it changed.
    /// @throw InputError naming the line (StrokePlayer::apply).
    size_t replay(const Stroke& line);
    /// Sets the user labels to @a labels (null: none) and the class table to @a classes, and
    /// forgets the undo history: a replay seeking back starts again from the volume it opened.
    void resetUserLabels(const openvdb::Int32Grid* labels, const ClassTable& classes);

    /// Switches mode; returns a line for the user (e.g. why predict cannot start yet).
    std::string setMode(SessionMode mode);
    SessionMode mode() const { return mMode; }

    /// Runs mean-field steps for at most @a budgetMs milliseconds (at least one step when any is
    /// scheduled) and the bookkeeping of the current mode. Call it once per rendered frame.
    /// With @a focus (world metres, e.g. the brush while the user paints) the steps are restricted
    /// to a box around it, sized so that a step fits the budget (a step over a whole room's
    /// flood front takes tens of milliseconds); the rest stays scheduled for later ticks. Without
    /// it, a step that would not fit the budget (after a prediction every band voxel changes) is
    /// sliced: the band's bounds are cut into slabs along their longest side and each tick steps
    /// the next slab, so a full sweep takes several frames but no frame stalls.
    TickReport tick(double budgetMs, const std::optional<Eigen::Vector3d>& focus = std::nullopt);

    /// Waits for the worker threads' current jobs (they read the sdf and colour grids) and keeps
    /// new ones from starting until resumeWorkers(). Call before changing the scene's geometry.
    void pauseWorkers();
    /// Lets workers run again. With @a geometryChanged the solver and the features re-read the
    /// scene before they are next needed: before a stroke, a mode change, a save, a prediction,
    /// and in tick() at most once a second while there are labels to propagate (a refresh reads
    /// the whole band, too slow for every frame of a replay).
    void resumeWorkers(bool geometryChanged);

    /// Forest updates published so far, and the samples they were trained on.
    size_t trainingUpdates() const;
    size_t trainingSamples() const { return mSamplesQueued; }
    /// Predictions applied so far.
    size_t predictionsApplied() const { return mPredictions; }
    /// Whether a forest has been trained (predict needs one).
    bool hasForest() const;

    /// Whether strokes were made since the last save().
    bool unsaved() const { return mUnsaved; }
    /// scene.label := the MPM labels of Q, and scene.labelSource their provenance (LabelSource.h):
    /// labels changed since the last update are Forest while predict mode has a prediction applied,
    /// Propagated otherwise. Mode switches, arriving predictions and save() call it, so that each
    /// change is put down to the mode that made it; the viewer's provenance view too.
    void updateLabelSources();

    /// Writes the scene with its current labels (label = MPM of Q, user_label, label_q,
    /// forest_label, label_source) to @a file atomically (Scene::save). Unless @a autosave, clears unsaved() and
    /// marks the undo steps saved (EditHistory::markSaved).
    void save(const std::filesystem::path& file, bool autosave = false);

private:
    /// Records @a edit for undo (joined to the last one with @a extendLast); false when it is empty.
    bool record(UserLabelEdit edit, bool extendLast);
    void startTraining();
    void pollTraining(TickReport& report);
    void pollPrediction(TickReport& report);
    const VoxelOrientedPatch& features();

    Scene mScene;
    SessionParams mParams;
    std::unique_ptr<MeanFieldSolver> mSolver;
    LabelSourceTracker mProvenance; ///< the labels and sources at the last updateLabelSources()
    EditHistory mHistory;
    std::unique_ptr<StrokePlayer> mPlayer; ///< replay(): made at its first line
    SessionMode mMode = SessionMode::Annotate;
    bool mUnsaved = false;
    bool mPaused = false;
    bool mStale = false;            ///< the scene changed since the solver and features read it
    bool mTopologyPending = false;  ///< a refresh changed Q's topology; the next tick reports it
    std::chrono::steady_clock::time_point mLastRefresh;
    int mFocusHalfWidth = 32;       ///< voxels; adapted to the budget
    int mSlabs = 1, mNextSlab = 0;  ///< slicing of unfocused steps, adapted to the budget
    void ensureFresh();
    /// Slab @a index of mSlabs of the band's bounds.
    openvdb::CoordBBox slab(int index) const;

    // Learning.
    std::optional<SceneFrame> mFrame;
    std::unique_ptr<VoxelOrientedPatch> mFeatures;
    std::unique_ptr<BackgroundTrainer> mTrainer;
    std::shared_ptr<TrainingSampler> mSampler;
    std::vector<float> mClassPrior; ///< temperedPrior of the class shares of the latest training labels
    std::chrono::steady_clock::time_point mLabelsTaken;
    std::future<SampleBatch> mNextBatch;
    size_t mSamplesQueued = 0;
    bool mLabelsChangedSinceSnapshot = true;
    std::future<openvdb::Int64Grid::Ptr> mNextPrediction;
    std::shared_ptr<const StreamingForest> mPredictedWith;
    bool mGeometryChangedSincePrediction = true;
    const UnarySource* mForestUnaries = nullptr;
    size_t mPredictions = 0;
};

} // namespace vdbpaint
