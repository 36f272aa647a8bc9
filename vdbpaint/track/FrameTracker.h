#pragma once
/// @file FrameTracker.h
/// @brief Frame-to-model camera tracking against the scene being fused (paper section 4, as in
/// KinectFusion).
///
/// @code
/// FrameTracker tracker(scene, TrackingParams{});
/// tracker.start(firstFrame.cameraToWorld);            // the first frame defines the world
/// integrator.integrate(firstFrame);
/// for (...) {
///     TrackingResult r = tracker.track(frame.depth, frame.intrinsics);
///     if (r.state != TrackingState::Lost) { frame.cameraToWorld = r.cameraToWorld; integrator.integrate(frame); }
/// }
/// @endcode
///
/// Each frame: the model is seen from the last good pose at the tracked resolution as the surface
/// points of the fused volume (render/SurfacePoints.h), splatted into point and normal maps
/// (internal/ModelMaps.h: a 3-level pyramid); the new frame's depth becomes a pyramid of points
/// and normals too; point-to-plane ICP
/// (internal/PointToPlaneIcp.h) aligns the new frame to the model view coarse to fine, starting
/// from the last good pose moved on by the last frame's motion. The result is checked: too few
/// correspondences, a high residual, a jump larger than a camera moves between frames or a
/// singular system mark the frame lost; the tracker then keeps the last good pose (and forgets
/// the motion), so the next frame is tracked against the model from there. Optionally
/// (photometricWeight) the frame's intensity joins the ICP, compared with the last tracked
/// frame's or with the model view's fused colour. Deterministic: the same frames give the same
/// poses whatever the thread count.

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/render/SurfacePoints.h"
#include "vdbpaint/scene/Scene.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace vdbpaint {

namespace internal {
class ModelSplatter;
struct IntensityLevel;
struct IcpSolution;
struct PointLevel;
} // namespace internal

/// How a frame is aligned to the model view.
enum class TrackingMethod {
    PointToPlane, ///< our ICP (internal/PointToPlaneIcp.h)
    OpenCv,       ///< OpenCV contrib's cv::rgbd::ICPOdometry on the same two depth images, for comparison
    OpenCvRgbd,   ///< OpenCV contrib's cv::rgbd::RgbdICPOdometry: ICP plus the photometric term against the
                  ///< last tracked frame's intensity, for comparison (ICP alone for frames without colour)
};

/// What our ICP's photometric term compares a frame's intensity with.
enum class PhotometricReference {
    LastFrame, ///< the last tracked frame's colour
    Model,     ///< the fused colour of the model view
};

struct TrackingParams {
    TrackingMethod method = TrackingMethod::PointToPlane;
    double minDepth = 0.2;              ///< metres; nearer depth is not tracked
    double maxDepth = 4.0;              ///< metres; farther depth is not tracked
    /// Frames wider than this (pixels) are tracked at half their resolution, halved again until
    /// they are not (640x480 at 320x240): each halving quarters the pixels the ICP matches.
    /// 0: full resolution.
    int maxTrackedWidth = 320;
    std::vector<int> iterations = {4, 5, 10}; ///< ICP steps per pyramid level, finest first (1-4 levels)
    double maxPointDistance = 0.1;      ///< metres between a point and its model correspondence
    double maxNormalAngleDegrees = 20.0; ///< between a point's normal and its correspondence's
    double huberDelta = 0.0025;         ///< metres: larger point-to-plane distances are weighted down (Huber)
    bool predictMotion = true;          ///< start ICP from the last pose moved by the last frame's motion
    /// Our ICP's photometric term: the weight of a squared intensity difference (intensities in
    /// [0, 1]) between the frame and the last tracked frame against a squared point-to-plane
    /// distance (metres); 0: depth only. Frames without colour are tracked on depth alone.
    double photometricWeight = 0.0;
    PhotometricReference photometricReference = PhotometricReference::LastFrame;
    // Loss detection:
    double minInlierFraction = 0.2;     ///< correspondences / frame points with a normal (full resolution)
    size_t minInliers = 200;            ///< correspondences at full resolution
    double maxResidual = 0.02;          ///< metres, RMS point-to-plane distance
    double maxTranslation = 0.15;       ///< metres between consecutive tracked poses
    double maxRotationDegrees = 15.0;   ///< between consecutive tracked poses
};

enum class TrackingState {
    Tracked, ///< aligned to the model: integrate the frame at cameraToWorld
    Lost,    ///< not aligned: cameraToWorld is the last good pose; do not integrate
};

struct TrackingResult {
    TrackingState state = TrackingState::Lost;
    Pose cameraToWorld = Pose::Identity();
    std::string reason;            ///< why the frame was lost (empty when tracked)
    size_t inliers = 0;            ///< correspondences at full resolution
    double inlierFraction = 0.0;   ///< of the frame's points with a normal
    double residual = 0.0;         ///< metres, RMS point-to-plane distance
    double translation = 0.0;      ///< metres moved from the last good pose
    double rotationDegrees = 0.0;  ///< turned from the last good pose
    int iterations = 0;            ///< ICP steps over all levels
    double modelViewMs = 0.0;      ///< the model view: surface points and their maps
    double alignMs = 0.0;          ///< pyramids and ICP
};

class FrameTracker {
public:
    /// @throw InputError for inconsistent @a params (depth range, no levels, non-positive limits).
    FrameTracker(const Scene& scene, const TrackingParams& params);
    ~FrameTracker();
    FrameTracker(FrameTracker&&) noexcept;

    /// Sets the pose of the frame that starts the model; tracking starts from it. Its @a colour
    /// (CV_8UC3 RGB, the depth's size; may be empty) is the first reference of a photometric term.
    void start(const Pose& cameraToWorld, const cv::Mat& colour = cv::Mat());
    bool started() const { return mStarted; }
    /// The last good pose.
    const Pose& pose() const { return mPose; }
    /// Whether tracking reads the scene's colour grid (the photometric term against the model):
    /// the integrator must flush after each frame.
    bool readsModelColour() const;

    /// Tracks a depth image (CV_32FC1 metres, 0 = invalid) against the model, with its @a colour
    /// (CV_8UC3 RGB registered to the depth; may be empty) where a photometric term is asked
    /// for. Requires start().
    /// @throw InputError when called before start() or with a depth image of another type.
    TrackingResult track(const cv::Mat& depth, const Intrinsics& intrinsics, const cv::Mat& colour = cv::Mat());

private:
    TrackingResult check(TrackingResult result, size_t sourcePoints, bool wellPosed) const;
    bool usesColour() const;
    /// The frame's motion from @a initial by the chosen method, with the photometric term where
    /// both the frame and the reference have intensities.
    internal::IcpSolution align(const cv::Mat& frameDepth, const Intrinsics& camera,
                                const std::vector<internal::PointLevel>& source,
                                const std::vector<internal::PointLevel>& target,
                                const std::vector<internal::IntensityLevel>& frameIntensities, const Pose& initial) const;
    std::vector<internal::IntensityLevel> intensities(const cv::Mat& colour) const;

    const Scene& mScene;
    TrackingParams mParams;
    VisibleSurface mSurface;                          ///< the model's points, buffers kept between frames
    std::unique_ptr<internal::ModelSplatter> mSplatter; ///< their maps, buffers kept between frames
    Pose mPose = Pose::Identity();
    Pose mMotion = Pose::Identity(); ///< last frame's camera motion, in the last camera's frame
    std::vector<internal::IntensityLevel> mReference; ///< intensity of the frame at mPose (photometric term)
    bool mStarted = false;
};

} // namespace vdbpaint
