#pragma once
// vdbpaint-viewer: a VTK window around a PaintSession. The surface is ray-cast on the CPU
// (SurfaceView) and shown as the window's background image; the brush ring, the sensor frustum,
// the legend and the status lines (with a sequence, the tracking state) are VTK props drawn over
// it. Mouse, keys and scripted events all enter through the interactor style, so a scripted
// paint takes the same path as a real one.
//
// The class's parts live in one file each: Viewer.cpp (the session: opening, painting, saving,
// the main loop), ViewerWindow.cpp (the window, the camera and the drawing), KeyMap.cpp (the keys),
// ScriptPlayer.cpp (scripted events), PaintingAids.cpp (paint suggestions, the segments view, the
// snap brush), SessionTimeline.cpp (the session log, recovery after a crash, --replay and its
// timeline); SequencePlayer fuses a sequence while it plays.
#include "viewer/KeyMap.h"
#include "viewer/SequencePlayer.h"

#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/label/GeodesicSuggestions.h"
#include "vdbpaint/render/SurfaceSplat.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/session/EventScript.h"
#include "vdbpaint/session/PaintSession.h"
#include "vdbpaint/session/SessionLog.h"
#include "vdbpaint/session/SessionReplay.h"
#include "vdbpaint/track/FrameTracker.h"

#include <vtkSmartPointer.h>

#include <atomic>
#include <bitset>
#include <chrono>
#include <deque>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

class vtkActor;
class vtkActor2D;
class vtkImageData;
class vtkPolyData;
class vtkRenderWindow;
class vtkRenderWindowInteractor;
class vtkRenderer;
class vtkTextActor;

namespace vdbpaint::viewer {

using Clock = std::chrono::steady_clock;

struct ViewerOptions {
    std::filesystem::path scene;      ///< volume to open (empty with a sequence)
    std::filesystem::path save;       ///< where Ctrl+S and --save write (default: the scene file)
    std::filesystem::path classes;    ///< class table replacing the scene's
    int width = 1024, height = 768;   ///< window size, pixels
    double autosaveMinutes = 3.0;     ///< 0 disables
    bool offscreen = false;           ///< scripted runs: render without showing a window
    double verticalFovDegrees = 45.0;
    SessionParams session;
    // Sequence replay.
    std::filesystem::path sequence;
    SequenceOptions sequenceOptions;
    std::string frames;               ///< FIRST:LAST:STEP
    double voxel = 0.006, truncation = 0.0; ///< metres (truncation 0: 4 voxels)
    FusionParams fusion;
    bool track = false;               ///< track the camera even when the sequence has poses (without, always)
    TrackingParams tracking;
    bool strict = false;              ///< the replay stops at the first frame that cannot be fused
    std::string posesOut;             ///< each save writes the fused frames' poses there (TUM; DIR/: 7-Scenes)
    std::filesystem::path replay;     ///< a session log to play back on the volume (--replay)
};

/// Figures a scripted run reports (and the status line shows).
struct ViewerStats {
    std::vector<double> paintFrameMs;   ///< frame times while a paint drag was active
    std::vector<double> frameMs;        ///< all frame times
    std::vector<double> latencyMs;      ///< stroke to first rendered propagation
    std::vector<double> fullViewMs;     ///< full-resolution views (splatted, or ray-cast while a sequence fuses)
    std::vector<double> playFrameMs;    ///< frame times while a sequence plays (fusing, rendering, the inset)
    static double median(std::vector<double> v);
};

class Viewer {
public:
    explicit Viewer(const ViewerOptions& options);
    ~Viewer();

    /// Opens the window and runs until the user quits. Returns the exit status.
    /// @throw InputError when a save failed and its strokes were never saved (they are kept in a
    /// fallback file the message names).
    int runInteractive();
    /// Replays @a events, then saves to options.save when it is set. Returns the exit status.
    /// @throw InputError as runInteractive does.
    int runScript(const std::vector<ScriptEvent>& events);
    const ViewerStats& stats() const { return mStats; }

    // Input, from the interactor style (VTK display pixels: origin bottom-left).
    void beginDrag(int x, int y, bool erase);
    void dragTo(int x, int y);
    void endDrag();
    void hover(int x, int y);
    void keyPress(const std::string& keysym, char character, bool ctrl, bool shift);
    void wheel(int steps); ///< brush radius
    bool dragging() const { return mDrag.active; }
    /// Called before every render of the window: re-casts the surface when the camera moved.
    void beforeRender();
    /// One frame of the main loop: sequence playback, session tick, redraw.
    void frame();
    /// The window asks to close (window manager, q, Escape).
    void requestQuit();
    /// Whether the camera has been still long enough for the full-resolution view and mean-field.
    bool cameraSettled() const;

private:
    struct Drag {
        bool active = false, erase = false, lasso = false, recorded = false;
        std::optional<Eigen::Vector3d> last;
        std::vector<Eigen::Vector2d> polygon; ///< lasso, image pixels
        std::set<int32_t> snapped;            ///< snap brush: the segments this drag painted whole
    };
    // The session (Viewer.cpp).
    void buildScene();
    void openSequence();
    void warnOfNewerAutosave();
    void paintSegment(int x, int y);
    void stepSequence();
    /// The frame just played was not fused: says why; with --strict the replay stops there.
    void frameSkipped();
    /// After the window closes: @throw InputError naming the frame where --strict stopped the replay.
    void reportStrictStop() const;
    void savePoses(); ///< --poses-out, with each save
    bool save(bool autosave); ///< false (with a message) when the volume could not be written
    std::filesystem::path keepUnsaved(); ///< after a failed save: the file that now holds the strokes
    /// When the last save of the volume failed: keeps its unsaved strokes (keepUnsaved) and throws
    /// InputError naming the file that failed and the one that holds them.
    void reportFailedSave();
    void exportDcc();
    void message(const std::string& text);
    void selectClass(int id);
    void setMode(SessionMode mode);
    void undoOrRedo(bool redo);
    /// The labels changed (a stroke, undo, redo, a prediction, fusion): the suggestions are stale.
    void labelsChanged();

    // Painting aids (PaintingAids.cpp).
    void nextSuggestion();
    /// Finds the suggestions on a worker thread, from a snapshot of the labels.
    void startSuggestions();
    /// In each frame: once the worker's suggestions are there, shows the first.
    void takeSuggestions();
    /// Turns to the next cached suggestion and says why; @a note is added to the message.
    void showNextSuggestion(const std::string& note);
    void toggleSegmentsView();
    /// The provenance view on/off: what set each label (painted, propagated, forest, none).
    void toggleProvenanceView();
    /// Brings scene.labelSource up to date (PaintSession::updateLabelSources), relinks the view
    /// to it and counts the voxels per source for the status line.
    void showProvenance();
    /// A display mode by name (the scripted `display` event): segments and provenance as their
    /// keys turn them on.
    void setDisplay(DisplayMode mode);
    void toggleSnapBrush();
    /// Makes scene.segment (default SegmentationParams) when it is missing or stale; false, with
    /// a message, when it cannot.
    bool ensureSegments();
    /// A snap-brush dab: paints the segments under @a stroke whole (@a join: into the drag's undo
    /// step); whether anything changed.
    bool snapPaint(const Stroke& stroke, bool join);

    // The session log, recovery and replay (SessionTimeline.cpp).
    /// Replays what the volume's session log holds since its last save (a crash), then logs on;
    /// whether it recovered anything.
    bool openSessionLog();
    /// Replays @a lines of the session log on the session; the number applied.
    size_t recover(const std::vector<Stroke>& lines);
    /// Appends @a line to the session log; any line but a brush line ends the logged drag.
    void logEvent(const Stroke& line);
    /// Appends a paint, erase or segments line, after a drag line when the drag's view is new.
    void logBrush(const Stroke& line);
    /// Whether the next brush line of the drag joins the logged drag (same view, nothing between).
    bool continuesLoggedDrag() const;
    void logClassAdded(int id);
    /// The session ended as it should (no failed save): a quit line, nothing to recover.
    void endSessionLog();
    void openReplay();
    void stepReplay(int events);
    void seekReplay(size_t event);
    /// A click or drag at display pixel (@a x, @a y) on the timeline seeks there.
    void seekReplayAt(int x, int y);
    void playReplay(); ///< in each frame while playing
    void toggleReplayPlaying();
    void changeReplaySpeed(double factor);
    std::string replayStatus() const;
    void buildTimeline();
    void updateTimeline();

    // The keys (KeyMap.cpp).
    static const std::vector<KeyBinding>& keyMap();
    void typeClassName(const std::string& keysym, char character);
    void answerQuit(const std::string& keysym);
    void chooseClassByKey(int digit, bool hide);
    void nextClass(int step);
    void cycleDisplay();

    // Scripted events (ScriptPlayer.cpp).
    void runEvent(const ScriptEvent& e);
    void scriptDrag(const ScriptEvent& e, bool right);
    void scriptKey(const ScriptEvent& e);
    void scriptType(const ScriptEvent& e);
    void scriptWait(double ms);

    // The window, the camera and the drawing (ViewerWindow.cpp).
    void buildWindow();
    void buildImageLayers();
    void buildLineActors();
    void buildText();
    void connectInteractor();
    void resetCamera();
    /// Moves the camera to look at the surface point @a spot face-on.
    void lookAtSurface(const Eigen::Vector3d& spot);
    /// The unit surface normal (sdf gradient) at the voxel nearest @a at; facing the camera where
    /// the gradient vanishes.
    Eigen::Vector3d surfaceNormal(const Eigen::Vector3d& at) const;
    void setCameraPose(const Pose& cameraToWorld, double verticalFovDegrees);
    Intrinsics viewIntrinsics() const;
    Pose viewPose() const;
    /// The depths at which @a pose may see the scene.
    DepthRange depthRange(const Pose& pose) const;
    void updateBounds();
    void refreshView();
    std::unique_ptr<SurfaceView> splattedView(const Intrinsics& k, const Pose& pose);
    void updateImage();
    void updateBrushRing(const std::optional<Eigen::Vector3d>& at);
    void updateFrustum();
    void updateInset();
    void updateLasso();
    /// Rings at the cached suggestions, the one at @a current highlighted; without it, none.
    void updateSuggestionMarkers(std::optional<size_t> current);
    void updateText();
    std::string statusText() const;  ///< statusLines(), then a prompt or the latest message
    std::string statusLines() const; ///< mode, figures, sequence and tracking, saved or not
    std::string trackingStatus() const; ///< the sequence's poses, or the tracking state
    void updateLegend();
    void render();
    void screenshot(const std::filesystem::path& file);
    Eigen::Vector2d imagePixel(int x, int y) const; ///< VTK display -> image pixel (y down)
    std::pair<int, int> displayPixel(const Eigen::Vector2d& p) const;

    ViewerOptions mOptions;
    std::unique_ptr<PaintSession> mSession;
    std::unique_ptr<SurfaceView> mView;
    bool mViewStale = true, mImageStale = true;
    Eigen::Vector3d mBoundsMin = Eigen::Vector3d::Zero(), mBoundsMax = Eigen::Vector3d::Zero(); ///< of the scene, world
    Clock::time_point mLastCameraChange;
    /// The surface points splatted into every view, at full resolution: of a volume, all of
    /// them, extracted once (its geometry does not change); while a sequence fuses, those in the
    /// view, extracted again for every view.
    VisibleSurface mSurface{kPictureBandVoxels};
    SurfaceSplat mSplat;
    bool mSurfaceExtracted = false;
    DisplayMode mDisplay = DisplayMode::Blend;
    std::bitset<256> mHidden;
    int mClass = 0;
    double mBrushRadius = 0.05;
    bool mLassoTool = false;
    bool mSnapBrush = false;
    bool mSegmentsStale = false; ///< the volume grew (fusion) since scene.segment was made
    DisplayMode mDisplayBeforeSegments = DisplayMode::Blend; ///< what the segments or provenance view returns to
    bool mProvenanceStale = true;      ///< labels changed since the provenance view was last updated
    Clock::time_point mProvenanceShown;
    LabelSourceCounts mSourceCounts;   ///< at that update
    std::optional<std::vector<Suggestion>> mSuggestions; ///< cached while the labels stay as they were
    std::future<std::vector<Suggestion>> mSuggesting;    ///< being found on a worker thread
    size_t mNextSuggestion = 0;
    /// Counts label changes; the suggestions are valid for the count they were started at.
    size_t mLabelGeneration = 0, mSuggestionGeneration = 0;
    Clock::time_point mSuggestionStart;
    Drag mDrag;
    std::optional<Clock::time_point> mStrokeTime; ///< for the latency figure
    bool mQuitAsked = false, mQuit = false;
    std::optional<std::string> mTyping; ///< a new class name being typed
    std::string mMessage;
    Clock::time_point mMessageTime, mLastAutosave, mLastFrame;
    TickReport mLastTick;
    std::deque<double> mRecentFrameMs;
    Clock::time_point mFpsShown;
    bool mTextDirty = true;
    ViewerStats mStats;
    bool mShowHelp = false;
    bool mSaveAtExit = false; ///< scripted runs save only where --save says
    std::optional<std::string> mSaveError; ///< why the last save of the volume failed, until one succeeds

    // Sequence replay.
    std::unique_ptr<SequencePlayer> mSequence;
    bool mPlaying = false, mFollow = true;
    std::optional<std::string> mStrictStop; ///< "file: reason" of the frame where --strict stopped the replay

    // The session log and --replay.
    std::unique_ptr<SessionLog> mLog;    ///< null with a sequence, a replay, or a log that cannot be written
    bool mDragLogged = false;            ///< the current drag's lines follow the last drag line logged
    std::string mLoggedDrag;             ///< that drag line (its camera)
    bool mLogFailureShown = false;
    std::unique_ptr<SessionReplay> mReplay;
    bool mReplayPlaying = false;
    double mReplaySpeed = 1.0;
    Clock::time_point mReplayTick;

    // VTK.
    vtkSmartPointer<vtkRenderWindow> mWindow;
    vtkSmartPointer<vtkRenderWindowInteractor> mInteractor;
    vtkSmartPointer<vtkRenderer> mBackground, mOverlay;
    vtkSmartPointer<vtkImageData> mImage, mInsetImage;
    vtkSmartPointer<vtkActor2D> mImageActor, mInsetActor;
    vtkSmartPointer<vtkPolyData> mRing, mFrustum, mLasso, mSpots, mCurrentSpot;
    vtkSmartPointer<vtkActor2D> mLassoActor;
    vtkSmartPointer<vtkPolyData> mTimeline;   ///< --replay: the events' ticks and the clock's marker
    vtkSmartPointer<vtkActor2D> mTimelineActor;
    vtkSmartPointer<vtkActor> mRingActor, mFrustumActor, mSpotsActor, mCurrentSpotActor;
    vtkSmartPointer<vtkTextActor> mStatus, mHelp;
    std::vector<vtkSmartPointer<vtkTextActor>> mLegend;
};

} // namespace vdbpaint::viewer
