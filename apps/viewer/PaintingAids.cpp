// The viewer's painting aids: where to paint next (paint suggestions, far from every stroke along
// the surface), the surface segments shown in colour, the provenance of the labels (painted,
// propagated, forest) shown in colour, and the snap brush that paints whole segments.
#include "viewer/Viewer.h"

#include "vdbpaint/label/SegmentPaint.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

namespace vdbpaint::viewer {

namespace {

/// Suggestions kept for the suggestion key to cycle through.
constexpr size_t kSuggestionCount = 10;

} // namespace

void Viewer::labelsChanged()
{
    ++mLabelGeneration;
    mProvenanceStale = true;
    updateSuggestionMarkers(std::nullopt); // they were found for the labels before
}

void Viewer::nextSuggestion()
{
    if (mSuggesting.valid()) {
        message("still looking for paint suggestions");
        return;
    }
    if (mSuggestions && mSuggestionGeneration != mLabelGeneration) mSuggestions.reset();
    if (!mSuggestions) startSuggestions();
    else showNextSuggestion("");
}

void Viewer::startSuggestions()
{
    // A second or more on a room: the worker reads a copy of the user labels, which the brush
    // changes meanwhile, and the sdf and colours (fusion waits for it).
    auto snapshot = std::make_shared<Scene>(mSession->scene());
    if (snapshot->userLabel) snapshot->userLabel = snapshot->userLabel->deepCopy();
    GeodesicSuggestionParams params;
    params.radius = mBrushRadius;
    mSuggestionGeneration = mLabelGeneration;
    mSuggestionStart = Clock::now();
    mSuggesting = std::async(std::launch::async, [snapshot, params] {
        return suggestGeodesicSpots(*snapshot, GeodesicParams{}, params, kSuggestionCount);
    });
    message("looking for paint suggestions");
}

void Viewer::takeSuggestions()
{
    if (!mSuggesting.valid() || mSuggesting.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
    try {
        mSuggestions = mSuggesting.get();
    }
    catch (const std::exception& e) {
        message(fmt::format("no suggestions: {}", e.what()));
        return;
    }
    mNextSuggestion = 0;
    showNextSuggestion(fmt::format(" (found in {:.0f} ms)", millisecondsSince(mSuggestionStart)));
}

void Viewer::showNextSuggestion(const std::string& note)
{
    if (mSuggestions->empty()) {
        message("no suggestions: every surface is near a stroke along the surface" + note);
        return;
    }
    const size_t i = mNextSuggestion++ % mSuggestions->size();
    const Suggestion& s = (*mSuggestions)[i];
    lookAtSurface(Eigen::Vector3d(s.position.x(), s.position.y(), s.position.z()));
    updateSuggestionMarkers(i);
    message(fmt::format("suggestion {} of {}: {}{}", i + 1, mSuggestions->size(), s.why, note));
}

bool Viewer::ensureSegments()
{
    Scene& scene = mSession->scene();
    if (scene.segment && !mSegmentsStale) return true;
    const auto start = Clock::now();
    SegmentationStats stats;
    try {
        scene.segment = segmentSurface(scene, SegmentationParams{}, &stats);
    }
    catch (const std::exception& e) {
        message(fmt::format("could not segment the surface: {}", e.what()));
        return false;
    }
    mSegmentsStale = false;
    if (mView) mView->relink(scene);
    mImageStale = true;
    message(fmt::format("segments: {} over {} surface voxels, computed in {:.2f} s", stats.segments, stats.surfaceVoxels,
                        1e-3 * millisecondsSince(start)));
    return true;
}

void Viewer::toggleSegmentsView()
{
    if (mDisplay == DisplayMode::Segments) {
        mDisplay = mDisplayBeforeSegments;
        mImageStale = true;
        return;
    }
    if (!ensureSegments()) return;
    if (mDisplay != DisplayMode::Provenance) mDisplayBeforeSegments = mDisplay;
    mDisplay = DisplayMode::Segments;
    mImageStale = true;
}

void Viewer::toggleProvenanceView()
{
    if (mDisplay == DisplayMode::Provenance) {
        mDisplay = mDisplayBeforeSegments;
        mImageStale = true;
        return;
    }
    if (mDisplay != DisplayMode::Segments) mDisplayBeforeSegments = mDisplay;
    mDisplay = DisplayMode::Provenance;
    showProvenance();
}

void Viewer::showProvenance()
{
    const auto start = Clock::now();
    mSession->updateLabelSources();
    const Scene& scene = mSession->scene();
    mSourceCounts = scene.labelSource ? countLabelSources(*scene.labelSource) : LabelSourceCounts{};
    if (mView) mView->relink(scene);
    mProvenanceStale = false;
    mProvenanceShown = Clock::now();
    mImageStale = mTextDirty = true;
    spdlog::debug("provenance updated in {:.1f} ms", millisecondsSince(start));
}

void Viewer::setDisplay(DisplayMode mode)
{
    if (mode == mDisplay) return;
    if (mode == DisplayMode::Segments) return toggleSegmentsView();
    if (mode == DisplayMode::Provenance) return toggleProvenanceView();
    mDisplay = mode;
    mImageStale = true;
}

void Viewer::toggleSnapBrush()
{
    if (mSnapBrush) {
        mSnapBrush = false;
        message("snap brush off: the brush paints the voxels under it");
        return;
    }
    const bool made = !mSession->scene().segment || mSegmentsStale;
    if (!ensureSegments()) return;
    mSnapBrush = true;
    // ensureSegments' line (how many, how long) stays on the status line too.
    message("snap brush on: a dab paints the whole surface segments it touches" + (made ? "; " + mMessage : std::string()));
}

bool Viewer::snapPaint(const Stroke& stroke, bool join)
{
    // The segments are those of when the brush was turned on: making them again while a
    // sequence fuses would cost seconds a dab.
    Scene& scene = mSession->scene();
    std::vector<int32_t> ids = segmentsUnderBrush(scene, stroke.radius, stroke.points, mView->visibleVoxels(scene));
    // The segments this drag painted already are whole: only new ones are painted.
    ids.erase(std::remove_if(ids.begin(), ids.end(), [&](int32_t id) { return mDrag.snapped.count(id) > 0; }), ids.end());
    if (ids.empty()) return false;
    mDrag.snapped.insert(ids.begin(), ids.end());
    if (!mSession->applyEdit([&](Scene& s) { return paintSegments(s, stroke.classId, ids); }, join)) return false;
    Stroke line;
    line.kind = Stroke::Kind::Segments;
    line.classId = stroke.classId;
    line.segments = ids;
    logBrush(line);
    return true;
}

} // namespace vdbpaint::viewer
