#include "vdbpaint/track/FrameTracker.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/render/SurfacePoints.h"
#include "vdbpaint/track/internal/IntensityMaps.h"
#include "vdbpaint/track/internal/ModelMaps.h"
#include "vdbpaint/track/internal/OpenCvIcp.h"
#include "vdbpaint/track/internal/PointMaps.h"
#include "vdbpaint/track/internal/PointToPlaneIcp.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace vdbpaint {

namespace {

constexpr int kMaxLevels = 4;
constexpr int kMinTrackedWidth = 40;

void checkParams(const TrackingParams& p)
{
    if (!(p.minDepth >= 0.0 && p.minDepth < p.maxDepth))
        throw InputError(fmt::format("tracking: the depth range [{}, {}] m is empty", p.minDepth, p.maxDepth));
    if (p.maxTrackedWidth != 0 && p.maxTrackedWidth < kMinTrackedWidth)
        throw InputError(fmt::format("tracking: the tracked width must be 0 (full resolution) or at least {} pixels, got {}",
                                     kMinTrackedWidth, p.maxTrackedWidth));
    if (p.iterations.empty() || p.iterations.size() > size_t(kMaxLevels))
        throw InputError(fmt::format("tracking: 1 to {} pyramid levels, got {}", kMaxLevels, p.iterations.size()));
    for (int n : p.iterations)
        if (n < 0) throw InputError(fmt::format("tracking: iterations per level must not be negative, got {}", n));
    if (!(p.maxPointDistance > 0 && p.maxResidual > 0 && p.maxTranslation > 0 && p.maxRotationDegrees > 0 &&
          p.maxNormalAngleDegrees > 0 && p.huberDelta > 0 && p.minInlierFraction >= 0 && p.minInlierFraction <= 1))
        throw InputError("tracking: distances, angles and limits must be positive and the inlier fraction in [0, 1]");
    if (!(p.photometricWeight >= 0.0 && std::isfinite(p.photometricWeight)))
        throw InputError(fmt::format("tracking: the photometric weight must be 0 or positive, got {}", p.photometricWeight));
}

internal::IcpSettings icpSettings(const TrackingParams& p)
{
    internal::IcpSettings s;
    s.iterations = p.iterations;
    s.maxDistance = float(p.maxPointDistance);
    s.minNormalCos = float(std::cos(p.maxNormalAngleDegrees * M_PI / 180.0));
    s.huberDelta = float(p.huberDelta);
    s.photometricWeight = float(p.photometricWeight);
    return s;
}

internal::OpenCvIcpSettings openCvSettings(const TrackingParams& p)
{
    internal::OpenCvIcpSettings s;
    s.icp = icpSettings(p);
    s.minDepth = float(p.minDepth);
    s.maxDepth = float(p.maxDepth);
    s.maxTranslation = p.maxTranslation;
    s.maxRotationDegrees = p.maxRotationDegrees;
    return s;
}

} // namespace

FrameTracker::FrameTracker(const Scene& scene, const TrackingParams& params)
    : mScene(scene), mParams(params),
      // The points' colours only feed the photometric term against the model.
      mSurface(kSurfaceBandVoxels, readsModelColour()), mSplatter(std::make_unique<internal::ModelSplatter>())
{
    checkParams(mParams);
}

FrameTracker::~FrameTracker() = default;
FrameTracker::FrameTracker(FrameTracker&&) noexcept = default;

void FrameTracker::start(const Pose& cameraToWorld, const cv::Mat& colour)
{
    mPose = cameraToWorld;
    mMotion = Pose::Identity();
    mReference = readsModelColour() ? std::vector<internal::IntensityLevel>{} : intensities(colour);
    mStarted = true;
}

bool FrameTracker::usesColour() const
{
    return mParams.method == TrackingMethod::OpenCvRgbd ||
           (mParams.method == TrackingMethod::PointToPlane && mParams.photometricWeight > 0.0);
}

bool FrameTracker::readsModelColour() const
{
    return mParams.method == TrackingMethod::PointToPlane && mParams.photometricWeight > 0.0 &&
           mParams.photometricReference == PhotometricReference::Model;
}

std::vector<internal::IntensityLevel> FrameTracker::intensities(const cv::Mat& colour) const
{
    if (!usesColour()) return {};
    return internal::intensityPyramid(colour, mParams.maxTrackedWidth, int(mParams.iterations.size()));
}

TrackingResult FrameTracker::track(const cv::Mat& depth, const Intrinsics& intrinsics, const cv::Mat& colour)
{
    if (!mStarted) throw InputError("FrameTracker::track: start() has not set the first pose");
    if (depth.type() != CV_32FC1 || depth.empty())
        throw InputError("FrameTracker::track: depth must be a CV_32FC1 image in metres");
    // The tracked resolution: the frame's camera and clipped depth, halved to maxTrackedWidth.
    Intrinsics camera = intrinsics;
    camera.width = depth.cols;
    camera.height = depth.rows;
    cv::Mat frameDepth = internal::clipDepth(depth, float(mParams.minDepth), float(mParams.maxDepth));
    while (mParams.maxTrackedWidth > 0 && camera.width > mParams.maxTrackedWidth) {
        frameDepth = internal::halveDepth(frameDepth, internal::kHalvingMaxDifference);
        camera = internal::halveIntrinsics(camera);
    }
    const int levels = int(mParams.iterations.size());

    TrackingResult result;
    auto t0 = std::chrono::steady_clock::now();
    const auto& model = mSurface.extract(mScene, camera, mPose, {mParams.minDepth, mParams.maxDepth});
    const auto& target = mSplatter->splat(model, camera, mPose, mScene.voxelSize(), levels);
    if (readsModelColour())
        mReference = internal::intensityPyramidOf(mSplatter->intensity(model), levels);
    result.modelViewMs = millisecondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    const auto source = internal::pointPyramid(frameDepth, camera, levels);
    std::vector<internal::IntensityLevel> frameIntensities = intensities(colour);
    const Pose initial = mParams.predictMotion ? mMotion : Pose::Identity();
    const internal::IcpSolution icp = align(frameDepth, camera, source, target, frameIntensities, initial);
    result.alignMs = millisecondsSince(t0);

    result.cameraToWorld = mPose * icp.sourceToTarget;
    result.inliers = icp.inliers;
    result.inlierFraction = icp.sourcePoints ? double(icp.inliers) / double(icp.sourcePoints) : 0.0;
    result.residual = icp.rmse;
    result.translation = icp.sourceToTarget.translation().norm();
    result.rotationDegrees = Eigen::AngleAxisd(icp.sourceToTarget.linear()).angle() * 180.0 / M_PI;
    result.iterations = icp.iterations;
    result = check(std::move(result), icp.sourcePoints, icp.wellPosed);

    if (result.state == TrackingState::Tracked) {
        mMotion = icp.sourceToTarget;
        mPose = result.cameraToWorld;
        if (!readsModelColour()) mReference = std::move(frameIntensities); // the next frame's reference
    } else {
        mMotion = Pose::Identity();
        result.cameraToWorld = mPose;
    }
    return result;
}

internal::IcpSolution FrameTracker::align(const cv::Mat& frameDepth, const Intrinsics& camera,
                                         const std::vector<internal::PointLevel>& source,
                                         const std::vector<internal::PointLevel>& target,
                                         const std::vector<internal::IntensityLevel>& frameIntensities,
                                         const Pose& initial) const
{
    const bool withColour = !frameIntensities.empty() && !mReference.empty();
    switch (mParams.method) {
    case TrackingMethod::OpenCv:
    case TrackingMethod::OpenCvRgbd: {
        const cv::Mat frameGrey = withColour ? internal::intensityBytes(frameIntensities[0]) : cv::Mat();
        const cv::Mat referenceGrey = withColour ? internal::intensityBytes(mReference[0]) : cv::Mat();
        return internal::alignWithOpenCv(frameDepth, internal::levelDepth(target[0]), camera, source, target, initial,
                                         openCvSettings(mParams), frameGrey, referenceGrey);
    }
    case TrackingMethod::PointToPlane: break;
    }
    const internal::IntensityPair pair{frameIntensities, mReference};
    return internal::alignPointToPlane(source, target, initial, icpSettings(mParams), withColour ? &pair : nullptr);
}

TrackingResult FrameTracker::check(TrackingResult r, size_t sourcePoints, bool wellPosed) const
{
    const TrackingParams& p = mParams;
    if (sourcePoints == 0) r.reason = "no depth with a surface normal in the tracked depth range";
    else if (r.inliers < p.minInliers || r.inlierFraction < p.minInlierFraction)
        r.reason = fmt::format("{} of {} points match the model ({:.0f} %; at least {} and {:.0f} % needed)", r.inliers,
                               sourcePoints, 100.0 * r.inlierFraction, p.minInliers, 100.0 * p.minInlierFraction);
    else if (!wellPosed) r.reason = "the geometry in view does not constrain the pose (e.g. a single plane)";
    else if (r.residual > p.maxResidual)
        r.reason = fmt::format("residual {:.1f} mm exceeds {:.1f} mm", 1000.0 * r.residual, 1000.0 * p.maxResidual);
    else if (r.translation > p.maxTranslation || r.rotationDegrees > p.maxRotationDegrees)
        r.reason = fmt::format("jump of {:.3f} m and {:.1f} degrees exceeds {} m or {} degrees", r.translation,
                               r.rotationDegrees, p.maxTranslation, p.maxRotationDegrees);
    r.state = r.reason.empty() ? TrackingState::Tracked : TrackingState::Lost;
    return r;
}

} // namespace vdbpaint
