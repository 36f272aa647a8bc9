#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/sample/SyntheticScene.h"
#include "vdbpaint/track/FrameTracker.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

using namespace vdbpaint;

namespace {

/// Frames of the built-in room along a 360-frame orbit (1 degree, 3 cm apart), 320x240, with noise.
struct RoomFrames {
    Intrinsics camera = sample::sampleIntrinsics(320, 240);
    std::vector<RgbdFrame> frames;
    explicit RoomFrames(int count)
    {
        const auto room = sample::SyntheticScene::builtin();
        const std::vector<Pose> path = room.cameraPath(360);
        std::mt19937_64 rng(3);
        for (int i = 0; i < count; ++i) {
            RgbdFrame f;
            f.depth = room.render(camera, path[size_t(i)], true, rng).depth;
            f.intrinsics = camera;
            f.cameraToWorld = path[size_t(i)];
            frames.push_back(f);
        }
    }
};

double metresBetween(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }
double degreesBetween(const Pose& a, const Pose& b)
{
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

} // namespace

TEST(FrameTracker, InconsistentParamsAndTrackingBeforeStartAreInputErrors)
{
    Scene scene(0.01, 0.04);
    TrackingParams p;
    p.minDepth = 5.0;
    EXPECT_THROW(FrameTracker(scene, p), InputError);
    p = TrackingParams{};
    p.iterations.clear();
    EXPECT_THROW(FrameTracker(scene, p), InputError);
    p = TrackingParams{};
    p.maxTrackedWidth = 10;
    EXPECT_THROW(FrameTracker(scene, p), InputError);
    FrameTracker tracker(scene, TrackingParams{});
    EXPECT_THROW(tracker.track(cv::Mat::zeros(240, 320, CV_32FC1), sample::sampleIntrinsics(320, 240)), InputError);
}

TEST(FrameTracker, NextFrameOfTheOrbitIsFoundFromThePreviousPose)
{
    const RoomFrames room(2);
    Scene scene(0.01, 0.04);
    {
        TsdfIntegrator integrator(scene, FusionParams{});
        integrator.integrate(room.frames[0]);
    }
    TrackingParams params;
    params.maxTrackedWidth = 0; // the frame's own 320x240
    FrameTracker tracker(scene, params);
    tracker.start(room.frames[0].cameraToWorld);
    const TrackingResult r = tracker.track(room.frames[1].depth, room.camera);
    ASSERT_EQ(r.state, TrackingState::Tracked) << r.reason;
    // It moved about 3 cm and 1 degree; found within the centimetre (a single noisy
    // frame pair: a few millimetres) and a tenth of a degree.
    EXPECT_GT(metresBetween(room.frames[0].cameraToWorld, room.frames[1].cameraToWorld), 0.025);
    EXPECT_LT(metresBetween(r.cameraToWorld, room.frames[1].cameraToWorld), 0.01);
    EXPECT_LT(degreesBetween(r.cameraToWorld, room.frames[1].cameraToWorld), 0.1);
    EXPECT_GT(r.inlierFraction, params.minInlierFraction);
    EXPECT_EQ(tracker.pose().matrix(), r.cameraToWorld.matrix());
}

TEST(FrameTracker, PoseDoesNotDependOnTheThreadCount)
{
    const RoomFrames room(2);
    Scene scene(0.01, 0.04);
    {
        TsdfIntegrator integrator(scene, FusionParams{});
        integrator.integrate(room.frames[0]);
    }
    const auto trackWith = [&](size_t threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        FrameTracker tracker(scene, TrackingParams{});
        tracker.start(room.frames[0].cameraToWorld);
        return tracker.track(room.frames[1].depth, room.camera).cameraToWorld;
    };
    EXPECT_EQ(trackWith(1).matrix(), trackWith(2).matrix());
}

TEST(FrameTracker, AFrameOfSomethingElseIsLostAndThePoseKept)
{
    const RoomFrames room(1);
    Scene scene(0.01, 0.04);
    {
        TsdfIntegrator integrator(scene, FusionParams{});
        integrator.integrate(room.frames[0]);
    }
    FrameTracker tracker(scene, TrackingParams{});
    tracker.start(room.frames[0].cameraToWorld);
    // A wall 0.6 m in front of the camera, which the model does not have.
    const TrackingResult r = tracker.track(cv::Mat(240, 320, CV_32FC1, cv::Scalar(0.6f)), room.camera);
    EXPECT_EQ(r.state, TrackingState::Lost);
    EXPECT_FALSE(r.reason.empty());
    EXPECT_EQ(r.cameraToWorld.matrix(), room.frames[0].cameraToWorld.matrix());
    EXPECT_EQ(tracker.pose().matrix(), room.frames[0].cameraToWorld.matrix());
}
