// The photometric term of the tracker: a textured plane sliding along itself, which the depth
// alone cannot follow (every slide fits a plane), tracked from its colour against the last
// frame and against the fused model's colour; the same poses whatever the thread count.
#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/track/FrameTracker.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

constexpr double kPlaneDepth = 1.0;
const Eigen::Vector3d kSlide(0.012, -0.007, 0.0); ///< metres along the plane between the frames

/// Grey in [0.2, 0.8] varying smoothly across the plane (periods of 8 and 6 cm).
double texture(const Eigen::Vector3d& world)
{
    return 0.5 + 0.3 * std::sin(2.0 * M_PI * world.x() / 0.08) * std::sin(2.0 * M_PI * world.y() / 0.06);
}

/// The plane z = kPlaneDepth seen from @a cameraToWorld (looking along +z), painted with texture().
RgbdFrame texturedPlane(const Pose& cameraToWorld)
{
    const Intrinsics k = testCamera();
    RgbdFrame f = renderFrame(k, cameraToWorld, planeHit({0, 0, 1}, kPlaneDepth));
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
            const double z = f.depth.at<float>(v, u);
            const Eigen::Vector3d world = cameraToWorld * Eigen::Vector3d((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
            const auto grey = static_cast<uint8_t>(std::lround(255.0 * texture(world)));
            f.color.at<cv::Vec3b>(v, u) = cv::Vec3b(grey, grey, grey);
        }
    return f;
}

struct SlidingPlane {
    RgbdFrame first = texturedPlane(Pose::Identity());
    RgbdFrame second = texturedPlane(Pose(Eigen::Translation3d(kSlide)));
    Scene scene = fusedCentimetreScene({first});

    TrackingResult track(const TrackingParams& params) const
    {
        FrameTracker tracker(scene, params);
        tracker.start(first.cameraToWorld, first.color);
        return tracker.track(second.depth, second.intrinsics, second.color);
    }
};

TrackingParams photometric(PhotometricReference reference)
{
    TrackingParams p;
    p.photometricWeight = 0.3;
    p.photometricReference = reference;
    return p;
}

double metresFromTruth(const TrackingResult& r) { return (r.cameraToWorld.translation() - kSlide).norm(); }

} // namespace

TEST(PhotometricTracking, TheDepthAloneCannotFollowAPlaneSlidingAlongItself)
{
    const SlidingPlane plane;
    const TrackingResult r = plane.track(TrackingParams{});
    EXPECT_EQ(r.state, TrackingState::Lost);
    EXPECT_NE(r.reason.find("does not constrain"), std::string::npos) << r.reason;
}

TEST(PhotometricTracking, TheLastFramesColourFindsTheSlide)
{
    const SlidingPlane plane;
    const TrackingResult r = plane.track(photometric(PhotometricReference::LastFrame));
    ASSERT_EQ(r.state, TrackingState::Tracked) << r.reason;
    EXPECT_LT(metresFromTruth(r), 0.001) << r.cameraToWorld.translation().transpose();
    EXPECT_LT(Eigen::AngleAxisd(r.cameraToWorld.linear()).angle() * 180.0 / M_PI, 0.05);
}

TEST(PhotometricTracking, TheModelsFusedColourFindsTheSlide)
{
    const SlidingPlane plane;
    const TrackingResult r = plane.track(photometric(PhotometricReference::Model));
    ASSERT_EQ(r.state, TrackingState::Tracked) << r.reason;
    // The model's colour is sampled at its 1 cm voxels: a little less exact than the frame's.
    EXPECT_LT(metresFromTruth(r), 0.002) << r.cameraToWorld.translation().transpose();
    EXPECT_LT(Eigen::AngleAxisd(r.cameraToWorld.linear()).angle() * 180.0 / M_PI, 0.1);
}

TEST(PhotometricTracking, FramesWithoutColourAreTrackedOnDepthAlone)
{
    const SlidingPlane plane;
    FrameTracker tracker(plane.scene, photometric(PhotometricReference::LastFrame));
    tracker.start(plane.first.cameraToWorld); // no colour: no reference
    EXPECT_EQ(tracker.track(plane.second.depth, plane.second.intrinsics, plane.second.color).state, TrackingState::Lost);
}

TEST(PhotometricTracking, PoseDoesNotDependOnTheThreadCount)
{
    const SlidingPlane plane;
    for (const PhotometricReference reference : {PhotometricReference::LastFrame, PhotometricReference::Model}) {
        const auto trackWith = [&](size_t threads) {
            const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
            return plane.track(photometric(reference)).cameraToWorld;
        };
        EXPECT_EQ(trackWith(1).matrix(), trackWith(2).matrix());
    }
}

TEST(PhotometricTracking, ANegativeWeightIsAnInputError)
{
    Scene scene(0.01, 0.04);
    TrackingParams p;
    p.photometricWeight = -0.1;
    EXPECT_THROW(FrameTracker(scene, p), InputError);
    p.photometricWeight = std::nan("");
    EXPECT_THROW(FrameTracker(scene, p), InputError);
}
