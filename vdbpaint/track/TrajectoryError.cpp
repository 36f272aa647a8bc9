#include "vdbpaint/track/TrajectoryError.h"

#include "vdbpaint/core/Error.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>

namespace vdbpaint {

namespace {

/// An RPE pair may be this fraction of delta (or maxTimeDifference, if more) off delta in time.
constexpr double kRpeDeltaTolerance = 0.1;

struct MatchedPose {
    double time;
    Pose estimate, groundTruth;
};

/// The ground-truth pose nearest in time to @a time within @a maxDifference, or nullptr
/// (@a sorted ordered by time).
const StampedPose* nearestInTime(const Trajectory& sorted, double time, double maxDifference)
{
    const auto after = std::lower_bound(sorted.begin(), sorted.end(), time,
                                        [](const StampedPose& p, double t) { return p.time < t; });
    const StampedPose* best = after != sorted.end() ? &*after : nullptr;
    if (after != sorted.begin() && (!best || time - std::prev(after)->time < best->time - time)) best = &*std::prev(after);
    return best && std::abs(best->time - time) <= maxDifference ? best : nullptr;
}

std::vector<MatchedPose> matchInTime(const Trajectory& estimate, Trajectory groundTruth, double maxDifference)
{
    std::stable_sort(groundTruth.begin(), groundTruth.end(),
                     [](const StampedPose& a, const StampedPose& b) { return a.time < b.time; });
    std::vector<MatchedPose> matched;
    for (const StampedPose& e : estimate)
        if (const StampedPose* g = nearestInTime(groundTruth, e.time, maxDifference))
            matched.push_back({e.time, e.cameraToWorld, g->cameraToWorld});
    std::stable_sort(matched.begin(), matched.end(), [](const MatchedPose& a, const MatchedPose& b) { return a.time < b.time; });
    return matched;
}

void absoluteError(const std::vector<MatchedPose>& matched, TrajectoryErrorReport& report)
{
    std::vector<Eigen::Vector3d> from, to;
    for (const MatchedPose& m : matched) {
        from.push_back(m.estimate.translation());
        to.push_back(m.groundTruth.translation());
    }
    report.alignment = bestRigidAlignment(from, to);
    std::vector<double> errors;
    double sum = 0.0, sumSquares = 0.0;
    for (size_t i = 0; i < from.size(); ++i) {
        const double e = (report.alignment * from[i] - to[i]).norm();
        errors.push_back(e);
        sum += e;
        sumSquares += e * e;
    }
    const double n = double(errors.size());
    report.ateRmse = std::sqrt(sumSquares / n);
    report.ateMean = sum / n;
    report.ateMax = *std::max_element(errors.begin(), errors.end());
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    report.ateMedian = errors[errors.size() / 2];
}

void relativeError(const std::vector<MatchedPose>& matched, double delta, double maxTimeDifference,
                   TrajectoryErrorReport& report)
{
    const double tolerance = std::max(maxTimeDifference, kRpeDeltaTolerance * delta);
    double translationSquares = 0.0, rotationSquares = 0.0;
    for (size_t i = 0; i < matched.size(); ++i) {
        // The pose nearest to delta later, if it lies within the pairing tolerance of that time.
        const double wanted = matched[i].time + delta;
        size_t best = i;
        for (size_t j = i + 1; j < matched.size(); ++j) {
            if (std::abs(matched[j].time - wanted) < std::abs(matched[best].time - wanted)) best = j;
            if (matched[j].time > wanted) break;
        }
        if (best == i || std::abs(matched[best].time - wanted) > tolerance) continue;
        const Pose gtMotion = matched[i].groundTruth.inverse() * matched[best].groundTruth;
        const Pose estMotion = matched[i].estimate.inverse() * matched[best].estimate;
        const Pose error = gtMotion.inverse() * estMotion;
        translationSquares += error.translation().squaredNorm();
        const double angle = Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI;
        rotationSquares += angle * angle;
        ++report.rpePairs;
    }
    if (report.rpePairs == 0) return;
    report.rpeTranslationRmse = std::sqrt(translationSquares / double(report.rpePairs));
    report.rpeRotationRmseDegrees = std::sqrt(rotationSquares / double(report.rpePairs));
}

} // namespace

Pose bestRigidAlignment(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to)
{
    if (from.size() != to.size()) throw InputError("rigid alignment: the point lists differ in length");
    if (from.size() < 3) throw InputError(fmt::format("rigid alignment: needs at least 3 points, got {}", from.size()));
    Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
    for (size_t i = 0; i < from.size(); ++i) {
        a.col(Eigen::Index(i)) = from[i];
        b.col(Eigen::Index(i)) = to[i];
    }
    Pose pose;
    pose.matrix() = Eigen::umeyama(a, b, false);
    return pose;
}

TrajectoryErrorReport trajectoryError(const Trajectory& estimate, const Trajectory& groundTruth,
                                      const TrajectoryErrorOptions& options)
{
    const std::vector<MatchedPose> matched = matchInTime(estimate, groundTruth, options.maxTimeDifference);
    if (matched.size() < 3)
        throw InputError(fmt::format("trajectory error: only {} of {} estimated poses have a ground-truth pose within {} "
                                     "in time (3 needed)",
                                     matched.size(), estimate.size(), options.maxTimeDifference));
    TrajectoryErrorReport report;
    report.matched = matched.size();
    absoluteError(matched, report);
    relativeError(matched, options.delta, options.maxTimeDifference, report);
    return report;
}

} // namespace vdbpaint
