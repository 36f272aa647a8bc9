#pragma once
/// @file SessionCurve.h
/// @brief The learning curve of a simulated session (eval/SimulatedSession.h): its file format and
/// the figures read off it.
///
/// File: tab-separated, a header line naming the columns, then a row per round (row 0: before any
/// stroke): `strokes overall class_average mean_iou seconds`, and with objects (instance mode)
/// `clicks_per_object` (strokes / objects). Scores with 4 decimals, seconds with 3. In instance
/// mode every object is a class, so mean_iou is the mean over objects of their IoU (AGILE3D's
/// multi-object mIoU) and class_average their mean recall.

#include "vdbpaint/eval/SimulatedSession.h"

#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

/// The header line, without newline; @a objects > 0 adds clicks_per_object.
std::string curveHeader(size_t objects);
/// A row, without newline.
std::string curveRow(const SessionRound& round, size_t objects);

/// Strokes so far at the first round whose overall accuracy is at least @a accuracy.
std::optional<size_t> strokesToReach(const std::vector<SessionRound>& rounds, double accuracy);

/// Clicks per object (strokes / @a objects) at the first round whose mean IoU is at least @a iou
/// (NoC@iou of AGILE3D's multi-object protocol).
std::optional<double> clicksToReachIou(const std::vector<SessionRound>& rounds, size_t objects, double iou);

struct IouAtClicks {
    double iou = 0;
    std::string how; ///< "round 3", or "interpolated between rounds 2 and 3"
};
/// The mean IoU after @a clicksPerObject clicks per object: the round's where a round has exactly
/// that many strokes, else linear in the strokes between the rounds before and after; nothing
/// beyond the last round.
std::optional<IouAtClicks> iouAtClicks(const std::vector<SessionRound>& rounds, size_t objects, double clicksPerObject);

} // namespace vdbpaint
