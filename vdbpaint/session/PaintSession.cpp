#include "vdbpaint/session/PaintSession.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

namespace vdbpaint {

namespace {

template <typename T>
bool ready(const std::future<T>& f)
{
    return f.valid() && f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

/// At most this many mean-field iterations settle Q when a session opens.
constexpr int kSettleIterations = 200;

/// The edit that turns the user labels @a now into @a target (null: no labels).
UserLabelEdit labelDifference(const openvdb::Int32Grid* now, const openvdb::Int32Grid* target)
{
    const auto valueOf = [](const openvdb::Int32Grid* grid, const openvdb::Coord& ijk) {
        return grid && grid->tree().isValueOn(ijk) ? grid->tree().getValue(ijk) : 0;
    };
    UserLabelEdit edit;
    if (now)
        for (auto it = now->cbeginValueOn(); it; ++it)
            if (const int32_t after = valueOf(target, it.getCoord()); after != *it) edit.changes.push_back({it.getCoord(), *it, after});
    if (target)
        for (auto it = target->cbeginValueOn(); it; ++it)
            if (*it != 0 && valueOf(now, it.getCoord()) == 0) edit.changes.push_back({it.getCoord(), 0, *it});
    edit.sortChanges();
    return edit;
}

} // namespace

PaintSession::PaintSession(Scene scene, const SessionParams& params)
    : mScene(std::move(scene)), mParams(params), mSolver(std::make_unique<MeanFieldSolver>(mScene, params.meanField)),
      mProvenance(mScene)
{
    // A new solver schedules every leaf; settling it here keeps the steps of the first frames
    // local (a whole-band step takes a quarter of a second on a room).
    solveToConvergence(*mSolver, kSettleIterations);
}

PaintSession::~PaintSession()
{
    // Workers read the scene: they must finish before it goes.
    pauseWorkers();
    mTrainer.reset();
}

bool PaintSession::applyStroke(const Stroke& stroke, const VoxelFilter& keep, bool extendLast)
{
    ensureFresh();
    UserLabelEdit edit = vdbpaint::applyStroke(mScene, *mSolver, stroke, keep);
    if (stroke.kind == Stroke::Kind::Enclose) {
        mUnsaved = mLabelsChangedSinceSnapshot = true;
        return true;
    }
    return record(std::move(edit), extendLast);
}

bool PaintSession::applyEdit(const std::function<UserLabelEdit(Scene&)>& edit, bool extendLast)
{
    ensureFresh();
    UserLabelEdit made = edit(mScene);
    noteUserLabelEdit(mScene, *mSolver, made);
    return record(std::move(made), extendLast);
}

bool PaintSession::record(UserLabelEdit edit, bool extendLast)
{
    if (!mHistory.record(std::move(edit), extendLast)) return false;
    mUnsaved = mLabelsChangedSinceSnapshot = true;
    return true;
}

bool PaintSession::undo()
{
    if (!mHistory.undo(mScene, *mSolver)) return false;
    mUnsaved = mLabelsChangedSinceSnapshot = true;
    return true;
}

bool PaintSession::redo()
{
    if (!mHistory.redo(mScene, *mSolver)) return false;
    mUnsaved = mLabelsChangedSinceSnapshot = true;
    return true;
}

size_t PaintSession::replay(const Stroke& line)
{
    ensureFresh();
    if (!mPlayer) mPlayer = std::make_unique<StrokePlayer>(mScene, *mSolver, mHistory);
    const size_t changed = mPlayer->apply(line);
    if (changed > 0 || line.kind == Stroke::Kind::Enclose || line.kind == Stroke::Kind::AddClass)
        mUnsaved = mLabelsChangedSinceSnapshot = true;
    return changed;
}

void PaintSession::resetUserLabels(const openvdb::Int32Grid* labels, const ClassTable& classes)
{
    ensureFresh();
    // As an edit, so that the solver forgets what the classes losing labels spread.
    const UserLabelEdit edit = labelDifference(mScene.userLabel.get(), labels);
    vdbpaint::redo(mScene, edit);
    noteUserLabelEdit(mScene, *mSolver, edit);
    mScene.classes = classes;
    mHistory.clear();
    mPlayer.reset();
    mUnsaved = mLabelsChangedSinceSnapshot = true;
}

int PaintSession::addClass(const std::string& name)
{
    const int id = mScene.classes.add(name);
    mUnsaved = true;
    return id;
}

std::string PaintSession::setMode(SessionMode mode)
{
    ensureFresh();
    updateLabelSources(); // what changed so far is the mode being left's
    mMode = mode;
    switch (mode) {
    case SessionMode::Annotate: return "annotate: strokes spread by mean-field";
    case SessionMode::Train: {
        startTraining();
        if (!mSampler || mSampler->classCount() == 0) return "train: nothing is labelled yet; paint some strokes first";
        const std::vector<size_t> sizes = mSampler->classSizes();
        return fmt::format("train: learning {} classes from {} labelled voxels", mSampler->classCount(),
                           std::accumulate(sizes.begin(), sizes.end(), size_t(0)));
    }
    case SessionMode::Predict:
        if (!hasForest()) return "predict: no forest yet; train first";
        return "predict: the forest labels what nobody painted";
    }
    return {};
}

const VoxelOrientedPatch& PaintSession::features()
{
    if (!mFeatures) {
        mFrame = estimateSceneFrame(mScene, mParams.up);
        mFeatures = std::make_unique<VoxelOrientedPatch>(mScene, *mFrame);
    }
    return *mFeatures;
}

void PaintSession::startTraining()
{
    // The snapshot: MPM labels of Q, user strokes included (clamped in Q).
    mSolver->writeLabels();
    TrainingSamplerParams sp;
    sp.perClass = mParams.perClass;
    sp.seed = mParams.forest.seed + 104729 * (mSamplesQueued + 1);
    auto sampler = std::make_shared<TrainingSampler>(*mScene.label, sp);
    mLabelsTaken = std::chrono::steady_clock::now();
    mLabelsChangedSinceSnapshot = false;
    if (sampler->classCount() == 0) return;
    const std::vector<size_t> sizes = sampler->classSizes();
    const double total = static_cast<double>(std::accumulate(sizes.begin(), sizes.end(), size_t(0)));
    std::vector<float> shares;
    for (size_t n : sizes) shares.push_back(static_cast<float>(double(n) / total));
    mClassPrior = temperedPrior(shares, kPriorPower);
    mSampler = std::move(sampler);
    if (!mTrainer) {
        const VoxelOrientedPatch& f = features();
        mTrainer = std::make_unique<BackgroundTrainer>(StreamingForest(f.schema(), mParams.forest),
                                                       mParams.trainerThreads);
    }
}

void PaintSession::pollTraining(TickReport& report)
{
    if (ready(mNextBatch)) {
        SampleBatch batch = mNextBatch.get();
        mSamplesQueued += batch.size();
        mTrainer->enqueue(std::move(batch));
    }
    if (mMode != SessionMode::Train || mPaused || !mSampler || mNextBatch.valid() || mTrainer->pending() > 0) return;
    if (mLabelsChangedSinceSnapshot && millisecondsSince(mLabelsTaken) > 1e3 * mParams.labelRefreshSeconds) {
        startTraining();
        report.message = fmt::format("train: labels retaken ({} classes)", mSampler->classCount());
    }
    const VoxelOrientedPatch* f = &features();
    mNextBatch = std::async(std::launch::async, [sampler = mSampler, f] {
        const LabelledVoxels draw = sampler->draw();
        SampleBatch batch;
        batch.dimension = f->dimension();
        batch.features.resize(draw.size() * size_t(batch.dimension));
        f->compute(draw.voxels, batch.features.data());
        batch.labels = draw.labels;
        return batch;
    });
}

void PaintSession::pollPrediction(TickReport& report)
{
    if (ready(mNextPrediction)) {
        const openvdb::Int64Grid::Ptr predictions = mNextPrediction.get();
        updateLabelSources(); // the changes before this prediction
        mScene.forestLabel = predictionLabels(*predictions, mScene);
        blendPredictions(mScene, *predictions, mParams.gamma);
        auto unaries = std::make_shared<ForestUnaries>(predictions, static_cast<int>(mScene.classes.size()), mParams.unaryWeight);
        mSolver->replaceUnarySource(mForestUnaries, unaries);
        mForestUnaries = unaries.get();
        ++mPredictions;
        mUnsaved = true;
        report.qChanged = report.topologyChanged = true;
        report.message = fmt::format("predict: {} voxels labelled by the forest", predictions->activeVoxelCount());
    }
    if (mMode != SessionMode::Predict || mPaused || mNextPrediction.valid() || !hasForest()) return;
    std::shared_ptr<const StreamingForest> forest = mTrainer->snapshot();
    if (forest == mPredictedWith && !mGeometryChangedSincePrediction) return;
    ensureFresh();
    mPredictedWith = forest;
    mGeometryChangedSincePrediction = false;
    // The worker sees the user labels as they are now; painting goes on meanwhile.
    Scene view = mScene;
    view.userLabel = mScene.userLabel ? mScene.userLabel->deepCopy() : nullptr;
    const VoxelOrientedPatch* f = &features();
    mNextPrediction = std::async(std::launch::async, [view = std::move(view), forest, f, prior = mClassPrior] {
        return predictBand(view, *f, *forest, nullptr, prior);
    });
}

TickReport PaintSession::tick(double budgetMs, const std::optional<Eigen::Vector3d>& focus)
{
    TickReport report;
    const auto start = std::chrono::steady_clock::now();
    if (mStale && !mPaused && (mScene.userLabel || mForestUnaries) && millisecondsSince(mLastRefresh) > 1000.0) ensureFresh();
    report.topologyChanged = mTopologyPending;
    mTopologyPending = false;
    if (mTrainer || mMode == SessionMode::Train) pollTraining(report);
    if (mTrainer) pollPrediction(report);
    double stepMs = 0;
    int emptySlabs = 0; // slabs in a row with no scheduled leaf: a whole cycle of them ends the tick
    while (true) {
        const auto s0 = std::chrono::steady_clock::now();
        MeanFieldStepStats s;
        if (focus) {
            const openvdb::Vec3d c = mScene.transform()->worldToIndex(openvdb::Vec3d(focus->x(), focus->y(), focus->z()));
            const openvdb::Coord centre = openvdb::Coord::round(c);
            s = mSolver->step(openvdb::CoordBBox(centre.offsetBy(-mFocusHalfWidth), centre.offsetBy(mFocusHalfWidth)));
        }
        else if (mSlabs > 1) {
            s = mSolver->step(slab(mNextSlab));
            mNextSlab = (mNextSlab + 1) % mSlabs;
            // An empty slab is no reason to stop: the others may hold scheduled leaves. So a tick
            // reports no steps only when nothing is scheduled anywhere, wherever it started.
            emptySlabs = s.leavesVisited == 0 ? emptySlabs + 1 : 0;
            if (s.leavesVisited == 0 && emptySlabs < mSlabs) continue;
        }
        else
            s = mSolver->step();
        if (s.leavesVisited == 0) break;
        const double ms = millisecondsSince(s0);
        stepMs += ms;
        // Half the budget per step: the focus box or the slabs follow the measured time.
        if (focus) {
            if (ms > 0.5 * budgetMs) mFocusHalfWidth = std::max(8, mFocusHalfWidth * 3 / 4);
            else if (ms < 0.25 * budgetMs) mFocusHalfWidth = std::min(512, mFocusHalfWidth * 5 / 4);
        }
        else if (ms > 0.5 * budgetMs && mSlabs < 64) {
            mSlabs *= 2;
            mNextSlab = 0;
        }
        else if (ms < 0.1 * budgetMs && mSlabs > 1 && mNextSlab == 0)
            mSlabs /= 2;
        ++report.steps;
        report.leavesVisited += s.leavesVisited;
        report.changedLabels += s.changedLabels;
        report.qChanged = report.qChanged || s.voxelsUpdated > 0;
        if (s.changedLabels == 0 && s.largestChange <= mSolver->params().tolerance) break;
        if (millisecondsSince(start) >= budgetMs) break;
    }
    if (report.steps) report.msPerStep = stepMs / report.steps;
    if (report.changedLabels) mLabelsChangedSinceSnapshot = true;
    return report;
}

openvdb::CoordBBox PaintSession::slab(int index) const
{
    openvdb::CoordBBox box = mScene.labelQ ? mScene.labelQ->evalActiveVoxelBoundingBox() : openvdb::CoordBBox();
    if (box.empty()) return box;
    const int axis = static_cast<int>(box.maxExtent());
    const int lo = box.min()[axis], extent = box.max()[axis] - lo + 1;
    openvdb::Coord a = box.min(), b = box.max();
    a[axis] = lo + int(int64_t(extent) * index / mSlabs);
    b[axis] = lo + int(int64_t(extent) * (index + 1) / mSlabs) - 1;
    return openvdb::CoordBBox(a, b);
}

void PaintSession::pauseWorkers()
{
    mPaused = true;
    if (mNextBatch.valid()) mNextBatch.wait();
    if (mNextPrediction.valid()) mNextPrediction.wait();
    if (mTrainer) mTrainer->waitIdle();
}

void PaintSession::resumeWorkers(bool geometryChanged)
{
    if (geometryChanged) mStale = mGeometryChangedSincePrediction = true;
    mPaused = false;
}

void PaintSession::ensureFresh()
{
    if (!mStale) return;
    // Workers read the features being refreshed.
    if (mNextBatch.valid()) mNextBatch.wait();
    if (mNextPrediction.valid()) mNextPrediction.wait();
    mSolver->refresh();
    if (mFeatures) mFeatures->refresh();
    mStale = false;
    mTopologyPending = true;
    mLastRefresh = std::chrono::steady_clock::now();
}

size_t PaintSession::trainingUpdates() const { return mTrainer ? mTrainer->published() : 0; }

bool PaintSession::hasForest() const { return mTrainer && mTrainer->published() > 0; }

void PaintSession::updateLabelSources()
{
    mSolver->writeLabels();
    mProvenance.update(mScene, mMode == SessionMode::Predict && mForestUnaries ? LabelSource::Forest : LabelSource::Propagated);
}

void PaintSession::save(const std::filesystem::path& file, bool autosave)
{
    ensureFresh();
    updateLabelSources();
    mScene.save(file);
    if (autosave) return;
    mUnsaved = false;
    mHistory.markSaved();
}

} // namespace vdbpaint
