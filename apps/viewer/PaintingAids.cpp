// The viewer's painting aids: where to paint next (paint suggestions from Q's uncertainty), the
// surface segments shown in colour, and the snap brush that paints whole segments.
#include "viewer/Viewer.h"

#include "vdbpaint/label/SegmentPaint.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <fmt/format.h>

#include <algorithm>

namespace vdbpaint::viewer {

namespace {

/// Suggestions kept for the suggestion key to cycle through.
constexpr size_t kSuggestionCount = 10;

} // namespace

void Viewer::labelsChanged()
{
    if (!mSuggestions) return;
    mSuggestions.reset();
    updateSuggestionMarkers(std::nullopt);
}

void Viewer::nextSuggestion()
{
    std::string found;
    if (!mSuggestions) {
        // Q lives in scene.labelQ as the solver updates it: the suggestions read the current labels.
        const auto start = Clock::now();
        try {
            mSuggestions = suggestPaintSpots(mSession->scene(), SuggestionParams{}, kSuggestionCount);
        }
        catch (const std::exception& e) {
            message(fmt::format("no suggestions: {}", e.what()));
            return;
        }
        mNextSuggestion = 0;
        found = fmt::format(" (found in {:.0f} ms)", msSince(start));
    }
    if (mSuggestions->empty()) {
        message("no suggestions: no uncertain surface is left away from the strokes" + found);
        return;
    }
    const size_t i = mNextSuggestion++ % mSuggestions->size();
    const Suggestion& s = (*mSuggestions)[i];
    lookAtSurface(Eigen::Vector3d(s.position.x(), s.position.y(), s.position.z()));
    updateSuggestionMarkers(i);
    message(fmt::format("suggestion {} of {}: {}{}", i + 1, mSuggestions->size(), s.why, found));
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
                        1e-3 * msSince(start)));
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
    mDisplayBeforeSegments = mDisplay;
    mDisplay = DisplayMode::Segments;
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

bool Viewer::snapPaint(const Stroke& stroke)
{
    Scene& scene = mSession->scene();
    if (!ensureSegments()) return false;
    std::vector<int32_t> ids = segmentsUnderBrush(scene, stroke.radius, stroke.points, mView->visibleVoxels(scene));
    // The segments this drag painted already are whole: only new ones are painted.
    ids.erase(std::remove_if(ids.begin(), ids.end(), [&](int32_t id) { return mDrag.snapped.count(id) > 0; }), ids.end());
    if (ids.empty()) return false;
    mDrag.snapped.insert(ids.begin(), ids.end());
    return mSession->applyEdit([&](Scene& s) { return paintSegments(s, stroke.classId, ids); }, mDrag.recorded);
}

} // namespace vdbpaint::viewer
