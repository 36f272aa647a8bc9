#include "viewer/Viewer.h"
#include "../vdbpaint/TrackingArgs.h" // tracksCamera, writePoses: as fuse does

#include "vdbpaint/core/Error.h"
#include "vdbpaint/export/DccExport.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <vtkActor2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>

#include <algorithm>
#include <cmath>
#include <unistd.h>

namespace vdbpaint::viewer {

namespace {

/// Mean-field time per rendered frame: labels visibly spread while painting stays fluid.
constexpr double kStepBudgetMs = 12.0;

/// Where the unsaved strokes of @a volume are autosaved: beside it.
std::filesystem::path autosavePath(const std::filesystem::path& volume)
{
    return std::filesystem::path(volume).replace_extension(".autosave.vdb");
}

} // namespace

Viewer::Viewer(const ViewerOptions& options) : mOptions(options), mSaveAtExit(!options.save.empty())
{
    buildScene();
    buildWindow();
    resetCamera();
    if (mSequence && mSequence->lastInput()) {
        updateInset();
        updateFrustum();
    }
    mLastAutosave = mLastFrame = mMessageTime = Clock::now();
}

Viewer::~Viewer()
{
    if (mSuggesting.valid()) mSuggesting.wait();
}

double ViewerStats::median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// --- the session --------------------------------------------------------------------------------

void Viewer::buildScene()
{
    const auto start = Clock::now();
    if (!mOptions.sequence.empty()) openSequence();
    else {
        Scene scene = Scene::load(mOptions.scene);
        if (!mOptions.classes.empty()) scene.classes = ClassTable::read(mOptions.classes);
        mSession = std::make_unique<PaintSession>(std::move(scene), mOptions.session);
        if (mOptions.save.empty()) mOptions.save = mOptions.scene;
        spdlog::info("{}: {} band voxels, opened in {:.1f} s", mOptions.scene.string(), mSession->solver().bandVoxelCount(),
                     millisecondsSince(start) * 1e-3);
    }
    Scene& scene = mSession->scene();
    const bool noClasses = scene.classes.size() < 2;
    if (noClasses) scene.classes.add("object"); // something to paint until Ctrl+N adds more
    mClass = scene.classes.classes()[1].id;
    updateBounds();
    bool recovered = false;
    if (!mOptions.replay.empty()) openReplay();
    else if (!mSequence) recovered = openSessionLog();
    if (noClasses) logClassAdded(mClass);
    if (!recovered) warnOfNewerAutosave(); // after a recovery from the log it is older news
    if (mSequence) stepSequence();
}

void Viewer::openSequence()
{
    mSequence = std::make_unique<SequencePlayer>(mOptions.sequence, mOptions.sequenceOptions, mOptions.frames);
    const double trunc = mOptions.truncation > 0 ? mOptions.truncation : 4.0 * mOptions.voxel;
    Scene scene(mOptions.voxel, trunc);
    if (!mOptions.classes.empty()) scene.classes = ClassTable::read(mOptions.classes);
    mSession = std::make_unique<PaintSession>(std::move(scene), mOptions.session);
    const bool track = cli::tracksCamera(mOptions.track, mSequence->reader(), mOptions.sequence.string());
    mSequence->attach(*mSession, mOptions.fusion, track ? std::optional(mOptions.tracking) : std::nullopt);
    if (mOptions.save.empty()) mOptions.save = mOptions.sequence.filename().string() + ".vdb";
}

/// An autosave newer than the file means the last session ended without saving.
void Viewer::warnOfNewerAutosave()
{
    const std::filesystem::path autosave = autosavePath(mOptions.save);
    std::error_code ec;
    if (std::filesystem::exists(autosave, ec) &&
        (!std::filesystem::exists(mOptions.save, ec) ||
         std::filesystem::last_write_time(autosave, ec) > std::filesystem::last_write_time(mOptions.save, ec))) {
        spdlog::warn("{} is newer than {}: an earlier session ended unsaved; open it to recover its strokes", autosave.string(),
                     mOptions.save.string());
        message(fmt::format("autosave {} is newer than {}: open it to recover", autosave.filename().string(),
                            mOptions.save.filename().string()));
    }
}

void Viewer::stepSequence()
{
    if (mStrictStop) {
        mPlaying = false;
        message(fmt::format("the replay stopped at {} (--strict)", *mStrictStop));
        return;
    }
    if (mSequence->finished()) {
        mPlaying = false;
        message("end of the sequence");
        return;
    }
    // It reads the grids fusion writes.
    if (mSuggesting.valid()) mSuggesting.wait();
    if (!mSequence->fuseNext()) {
        frameSkipped();
        return;
    }
    updateBounds();
    labelsChanged();
    mSegmentsStale = mSession->scene().segment != nullptr;
    if (mFollow && mWindow) resetCamera();
    if (mWindow) {
        updateInset();
        updateFrustum();
    }
    mViewStale = true;
}

void Viewer::frameSkipped()
{
    const std::string& why = mSequence->skipped().back();
    if (mOptions.strict) {
        mStrictStop = why;
        mPlaying = false;
        message(fmt::format("the replay stopped at {} (--strict)", why));
    }
    else message(fmt::format("skipped {}", why));
    if (mWindow) updateFrustum(); // a lost frame turns it red
}

void Viewer::reportStrictStop() const
{
    if (mStrictStop) throw InputError(fmt::format("{} (--strict: the replay stopped there)", *mStrictStop));
}

void Viewer::message(const std::string& text)
{
    mMessage = text;
    mMessageTime = Clock::now();
    mTextDirty = true;
    spdlog::info("{}", text);
}

bool Viewer::save(bool autosave)
{
    const std::filesystem::path target = autosave ? autosavePath(mOptions.save) : mOptions.save;
    try {
        mSession->save(target, autosave);
    }
    catch (const std::exception& e) {
        message(fmt::format("could not {} {}: {}", autosave ? "autosave to" : "save", target.string(), e.what()));
        if (!autosave) mSaveError = mMessage;
        mLastAutosave = Clock::now();
        return false;
    }
    if (!autosave) {
        std::error_code ec;
        std::filesystem::remove(autosavePath(mOptions.save), ec);
        mSaveError.reset();
    }
    message(fmt::format("{} {}", autosave ? "autosaved" : "saved", target.string()));
    mLastAutosave = Clock::now();
    if (autosave) return true;
    savePoses();
    Stroke saved;
    saved.kind = Stroke::Kind::Save;
    saved.text = std::filesystem::absolute(target).string();
    logEvent(saved);
    return true;
}

void Viewer::savePoses()
{
    if (!mSequence || mOptions.posesOut.empty()) return;
    try {
        cli::writePoses(mOptions.posesOut, mSequence->trajectory());
    }
    catch (const std::exception& e) {
        message(fmt::format("could not write the poses: {}", e.what()));
    }
}

std::filesystem::path Viewer::keepUnsaved()
{
    // Beside the save target, else beside the volume opened, else in the temporary folder.
    std::vector<std::filesystem::path> candidates{autosavePath(mOptions.save)};
    if (!mOptions.scene.empty()) candidates.push_back(autosavePath(mOptions.scene));
    std::error_code ec;
    const std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
    if (!ec) candidates.push_back(tmp / fmt::format("vdbpaint-viewer-unsaved-{}.vdb", ::getpid()));
    std::string reason;
    for (const std::filesystem::path& file : candidates) {
        try {
            mSession->save(file, true);
            return std::filesystem::absolute(file);
        }
        catch (const std::exception& e) {
            reason = e.what();
        }
    }
    throw InputError(fmt::format("{}; the unsaved strokes could not be kept anywhere either ({})", *mSaveError, reason));
}

void Viewer::reportFailedSave()
{
    if (!mSaveError) return;
    if (!mSession->unsaved()) throw InputError(*mSaveError);
    const std::filesystem::path kept = keepUnsaved();
    throw InputError(fmt::format("{}; the unsaved strokes are kept in {} (open it to go on)", *mSaveError, kept.string()));
}

void Viewer::exportDcc()
{
    const std::filesystem::path target = std::filesystem::path(mOptions.save).replace_extension(".dcc.vdb");
    try {
        mSession->updateLabelSources(); // the labels and their sources as shown
        const auto grids = exportDccVdb(mSession->scene(), target);
        message(fmt::format("exported {} ({} grids) for Houdini/Blender", target.string(), grids.size()));
    }
    catch (const std::exception& e) {
        message(fmt::format("could not export: {}", e.what()));
    }
}

void Viewer::requestQuit()
{
    // A replay's labels are the log's: quitting loses nothing.
    if (mSession->unsaved() && !mReplay) mQuitAsked = true;
    else {
        mQuit = true;
        if (mInteractor) mInteractor->TerminateApp();
    }
}

// --- painting -----------------------------------------------------------------------------------

void Viewer::beginDrag(int x, int y, bool erase)
{
    if (mReplay) return seekReplayAt(x, y); // the replay's labels are the log's: no painting
    mDrag = Drag{};
    mDragLogged = false;
    mDrag.active = true;
    mDrag.erase = erase;
    mDrag.lasso = mLassoTool && !erase;
    // Picking and visibility need the view of the current camera.
    beforeRender();
    dragTo(x, y);
}

void Viewer::dragTo(int x, int y)
{
    if (mReplay) return seekReplayAt(x, y);
    if (mDrag.lasso) {
        mDrag.polygon.push_back(imagePixel(x, y));
        updateLasso();
    }
    else paintSegment(x, y);
}

void Viewer::paintSegment(int x, int y)
{
    const Eigen::Vector2d px = imagePixel(x, y);
    const std::optional<Eigen::Vector3d> hit = mView->pick(px.x(), px.y());
    updateBrushRing(hit);
    if (!hit) {
        mDrag.last.reset(); // a drag that leaves the surface starts a new segment where it returns
        return;
    }
    Stroke stroke;
    stroke.kind = mDrag.erase ? Stroke::Kind::Erase : Stroke::Kind::Paint;
    stroke.classId = mClass;
    stroke.radius = mBrushRadius;
    if (mDrag.last) stroke.points.push_back(*mDrag.last);
    stroke.points.push_back(*hit);
    mDrag.last = hit;
    try {
        // A drag is one undo step, in the session log too: a new drag line there starts another.
        const bool join = mDrag.recorded && continuesLoggedDrag();
        bool changed = false;
        if (mSnapBrush && !mDrag.erase) changed = snapPaint(stroke, join);
        else if ((changed = mSession->applyStroke(stroke, mView->visibleVoxels(mSession->scene()), join))) logBrush(stroke);
        if (changed) {
            mDrag.recorded = true;
            if (!mStrokeTime) mStrokeTime = Clock::now();
            labelsChanged();
        }
    }
    catch (const InputError& e) {
        message(e.what());
    }
}

void Viewer::endDrag()
{
    if (mDrag.lasso && mDrag.polygon.size() >= 3) {
        Stroke stroke;
        stroke.kind = Stroke::Kind::Enclose;
        stroke.classId = mClass;
        stroke.cameraToWorld = viewPose();
        stroke.intrinsics = viewIntrinsics();
        stroke.polygon = mDrag.polygon;
        try {
            mSession->applyStroke(stroke);
            logEvent(stroke);
            mStrokeTime = Clock::now();
            labelsChanged();
            message(fmt::format("enclosed: class {} from the colours inside the lasso", mClass));
        }
        catch (const InputError& e) {
            message(e.what());
        }
    }
    mDrag = Drag{};
    mLassoActor->VisibilityOff();
}

void Viewer::hover(int x, int y)
{
    if (!mView) return;
    const Eigen::Vector2d px = imagePixel(x, y);
    updateBrushRing(mView->pick(px.x(), px.y()));
    mWindow->Render();
}

void Viewer::wheel(int steps)
{
    mBrushRadius = std::clamp(mBrushRadius * std::pow(1.15, steps), 0.5 * mSession->scene().voxelSize(), 2.0);
    message(fmt::format("brush radius {:.1f} cm", 100.0 * mBrushRadius));
}

void Viewer::setMode(SessionMode mode)
{
    message(mSession->setMode(mode));
    Stroke line;
    line.kind = Stroke::Kind::Mode;
    line.text = modeName(mode);
    logEvent(line);
}

void Viewer::selectClass(int id)
{
    if (!mSession->scene().classes.contains(id) || id == 0) {
        message(fmt::format("class {} is not in the class table", id));
        return;
    }
    mClass = id;
}

// --- the main loop ------------------------------------------------------------------------------

void Viewer::frame()
{
    if (mQuit) return;
    if (mPlaying) stepSequence();
    if (mReplayPlaying) playReplay();
    takeSuggestions();
    // While the camera moves, rendering has the machine; while the user paints, mean-field works
    // around the brush.
    if (cameraSettled()) mLastTick = mSession->tick(kStepBudgetMs, mDrag.active ? mDrag.last : std::nullopt);
    else mLastTick = TickReport{};
    if (!mLastTick.message.empty()) message(mLastTick.message);
    if (mLastTick.topologyChanged && mView) mView->relink(mSession->scene());
    if (mLastTick.topologyChanged) labelsChanged(); // a prediction arrived, or the solver re-read the volume
    if (mLastTick.qChanged) mImageStale = true;
    if (mLastTick.changedLabels > 0) mProvenanceStale = true;
    // The provenance view follows the labels, at most once a second and not during a drag (an
    // update reads the whole band).
    if (mDisplay == DisplayMode::Provenance && mProvenanceStale && !mDrag.active && millisecondsSince(mProvenanceShown) > 1000.0)
        showProvenance();
    if (mOptions.autosaveMinutes > 0 && mSession->unsaved() && !mReplay && millisecondsSince(mLastAutosave) > 6e4 * mOptions.autosaveMinutes)
        save(true);
    // An idle window is not redrawn: llvmpipe would spend a core on it.
    if (mImageStale || mViewStale || mTextDirty || mLastTick.steps > 0 || mPlaying || mReplayPlaying || mDrag.active) render();
}

int Viewer::runInteractive()
{
    mInteractor->Initialize();
    mInteractor->CreateRepeatingTimer(10);
    render();
    mInteractor->Start();
    endSessionLog();
    reportFailedSave();
    reportStrictStop();
    return 0;
}

} // namespace vdbpaint::viewer
