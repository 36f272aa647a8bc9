#pragma once
/// @file TrajectoryError.h
/// @brief Absolute trajectory error and relative pose error, as the TUM RGB-D benchmark defines
/// them (Sturm et al. 2012).
///
/// Poses are matched by time: each estimated pose takes the ground-truth pose nearest in time,
/// within maxTimeDifference. ATE: the RMSE of the camera positions after the rigid motion that
/// best aligns the estimated positions to the ground truth (Horn / Umeyama, no scale). RPE: over
/// every pair of matched poses @a delta apart in time, the error of the estimated relative motion,
/// E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) (a pair's time difference may be off delta by a tenth of it, or
/// by maxTimeDifference if more); with delta = 1 s its RMSE is the drift per second.

#include "vdbpaint/track/Trajectory.h"

#include <cstddef>

namespace vdbpaint {

struct TrajectoryErrorOptions {
    double maxTimeDifference = 0.02; ///< seconds (frame indices: any value below 0.5 pairs equal indices)
    double delta = 1.0;              ///< time between the two poses of an RPE pair (seconds or frames)
};

struct TrajectoryErrorReport {
    size_t matched = 0;           ///< estimated poses with a ground-truth pose
    double ateRmse = 0.0;         ///< metres
    double ateMean = 0.0, ateMedian = 0.0, ateMax = 0.0; ///< metres
    size_t rpePairs = 0;
    double rpeTranslationRmse = 0.0; ///< metres per delta
    double rpeRotationRmseDegrees = 0.0; ///< degrees per delta
    Pose alignment = Pose::Identity(); ///< maps the estimated positions onto the ground truth
};

/// The rigid motion that best maps @a from onto @a to (equal-length point lists, least squares).
/// @throw InputError for fewer than 3 points or lists of different lengths.
Pose bestRigidAlignment(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

/// @throw InputError when fewer than 3 poses match in time.
TrajectoryErrorReport trajectoryError(const Trajectory& estimate, const Trajectory& groundTruth,
                                      const TrajectoryErrorOptions& options = {});

} // namespace vdbpaint
