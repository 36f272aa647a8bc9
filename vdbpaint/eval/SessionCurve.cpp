#include "vdbpaint/eval/SessionCurve.h"

#include <fmt/format.h>

namespace vdbpaint {

std::string curveHeader(size_t objects)
{
    return objects > 0 ? "strokes\toverall\tclass_average\tmean_iou\tseconds\tclicks_per_object"
                       : "strokes\toverall\tclass_average\tmean_iou\tseconds";
}

std::string curveRow(const SessionRound& round, size_t objects)
{
    const LabelScores& s = round.scores;
    std::string row = fmt::format("{}\t{:.4f}\t{:.4f}\t{:.4f}\t{:.3f}", round.strokes, s.overallAccuracy, s.classAverageAccuracy,
                                  s.meanIoU, round.seconds);
    if (objects > 0) row += fmt::format("\t{:.3f}", double(round.strokes) / double(objects));
    return row;
}

std::optional<size_t> strokesToReach(const std::vector<SessionRound>& rounds, double accuracy)
{
    for (const SessionRound& r : rounds)
        if (r.scores.overallAccuracy >= accuracy) return r.strokes;
    return std::nullopt;
}

std::optional<double> clicksToReachIou(const std::vector<SessionRound>& rounds, size_t objects, double iou)
{
    for (const SessionRound& r : rounds)
        if (r.scores.meanIoU >= iou) return double(r.strokes) / double(objects);
    return std::nullopt;
}

std::optional<IouAtClicks> iouAtClicks(const std::vector<SessionRound>& rounds, size_t objects, double clicksPerObject)
{
    const double strokes = clicksPerObject * double(objects);
    for (size_t i = 0; i < rounds.size(); ++i) {
        const double here = double(rounds[i].strokes);
        if (here == strokes) return IouAtClicks{rounds[i].scores.meanIoU, fmt::format("round {}", rounds[i].round)};
        if (here < strokes || i == 0) continue;
        const SessionRound& before = rounds[i - 1];
        const double t = (strokes - double(before.strokes)) / (here - double(before.strokes));
        return IouAtClicks{before.scores.meanIoU + t * (rounds[i].scores.meanIoU - before.scores.meanIoU),
                           fmt::format("interpolated between rounds {} and {}", before.round, rounds[i].round)};
    }
    return std::nullopt;
}

} // namespace vdbpaint
