#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/track/Trajectory.h"
#include "vdbpaint/track/TrajectoryError.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

Pose makePose(double angleDegrees, const Eigen::Vector3d& axis, const Eigen::Vector3d& translation)
{
    Pose p = Pose::Identity();
    p.linear() = Eigen::AngleAxisd(angleDegrees * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    p.translation() = translation;
    return p;
}

/// A camera moving along x at 1 m/s and turning about z, sampled at 10 Hz for 5 s.
Trajectory groundTruthPath()
{
    Trajectory path;
    for (int i = 0; i <= 50; ++i) {
        const double t = 0.1 * i;
        path.push_back({t, makePose(10.0 * t, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(t, 0.2 * std::sin(t), 1.5))});
    }
    return path;
}

} // namespace

TEST(TrajectoryError, BestRigidAlignmentRecoversAKnownMotion)
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
    const Pose known = makePose(37.0, Eigen::Vector3d(1, -2, 0.5), Eigen::Vector3d(0.3, -1.2, 2.5));
    std::vector<Eigen::Vector3d> from, to;
    for (int i = 0; i < 20; ++i) {
        from.emplace_back(coordinate(rng), coordinate(rng), coordinate(rng));
        to.push_back(known * from.back());
    }
    const Pose found = bestRigidAlignment(from, to);
    EXPECT_LT((found.matrix() - known.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_THROW(bestRigidAlignment({from[0], from[1]}, {to[0], to[1]}), InputError);
}

TEST(TrajectoryError, RigidlyMovedTrajectoryHasNoError)
{
    const Trajectory gt = groundTruthPath();
    const Pose moved = makePose(-60.0, Eigen::Vector3d(0.2, 1, 0), Eigen::Vector3d(5, 4, -3));
    Trajectory estimate = gt;
    for (StampedPose& p : estimate) p.cameraToWorld = moved * p.cameraToWorld;
    const TrajectoryErrorReport r = trajectoryError(estimate, gt);
    EXPECT_EQ(r.matched, gt.size());
    EXPECT_LT(r.ateRmse, 1e-9);
    EXPECT_LT(r.rpeTranslationRmse, 1e-9);
    EXPECT_LT(r.rpeRotationRmseDegrees, 1e-6);
    EXPECT_EQ(r.rpePairs, gt.size() - 10); // pairs 1 s apart
    EXPECT_TRUE((r.alignment * moved).matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-9));
}

TEST(TrajectoryError, NoiseOfKnownSizeBoundsTheAte)
{
    const Trajectory gt = groundTruthPath();
    Trajectory estimate = gt;
    // Every position 2 cm off, in alternating directions: the true alignment leaves 2 cm
    // everywhere and the best one at most that.
    for (size_t i = 0; i < estimate.size(); ++i)
        estimate[i].cameraToWorld.translation() += Eigen::Vector3d(0, 0, i % 2 ? 0.02 : -0.02);
    const TrajectoryErrorReport r = trajectoryError(estimate, gt);
    EXPECT_LE(r.ateRmse, 0.02 + 1e-12);
    EXPECT_GT(r.ateRmse, 0.019);
    EXPECT_GE(r.ateMax, r.ateRmse);
    EXPECT_LT(r.ateMax, 0.03);
}

TEST(TrajectoryError, RpeMeasuresDriftPerSecond)
{
    // Travelling 10 % too far: 0.1 m too far each second along a straight path.
    Trajectory gt, estimate;
    for (int i = 0; i <= 30; ++i) {
        const double t = 0.1 * i;
        gt.push_back({t, makePose(0.0, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(t, 0, 0))});
        estimate.push_back({t, makePose(0.0, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1.1 * t, 0, 0))});
    }
    const TrajectoryErrorReport r = trajectoryError(estimate, gt);
    EXPECT_NEAR(r.rpeTranslationRmse, 0.1, 1e-9);
    EXPECT_NEAR(r.rpeRotationRmseDegrees, 0.0, 1e-9);
    TrajectoryErrorOptions half;
    half.delta = 0.5;
    EXPECT_NEAR(trajectoryError(estimate, gt, half).rpeTranslationRmse, 0.05, 1e-9);
}

TEST(TrajectoryError, PosesArePairedByTimeWithinTheLimit)
{
    const Trajectory gt = groundTruthPath();
    Trajectory shifted = gt;
    for (StampedPose& p : shifted) p.time += 0.01;
    EXPECT_EQ(trajectoryError(shifted, gt).matched, gt.size());
    for (StampedPose& p : shifted) p.time += 0.03; // 0.04 s off: nothing pairs within 0.02 s
    EXPECT_THROW(trajectoryError(shifted, gt), InputError);
}

TEST(Trajectory, TumFileRoundTripsWithIntegerAndFractionalTimes)
{
    TempDir tmp;
    Trajectory path = groundTruthPath();
    path[0].time = 3.0;
    path[1].time = 1305031102.175304;
    writeTumTrajectory(tmp.path / "t.txt", path);
    const std::string text = readText(tmp.path / "t.txt");
    EXPECT_NE(text.find("\n3 "), std::string::npos);
    EXPECT_NE(text.find("\n1305031102.175304 "), std::string::npos);
    const Trajectory back = readTumTrajectory(tmp.path / "t.txt");
    ASSERT_EQ(back.size(), path.size());
    for (size_t i = 0; i < path.size(); ++i) {
        EXPECT_NEAR(back[i].time, path[i].time, 1e-6);
        EXPECT_LT((back[i].cameraToWorld.matrix() - path[i].cameraToWorld.matrix()).cwiseAbs().maxCoeff(), 1e-8);
    }
}

TEST(Trajectory, BadLinesAreInputErrorsNamingFileAndLine)
{
    TempDir tmp;
    const auto messageFor = [&](const std::string& text) {
        writeText(tmp.path / "bad.txt", text);
        try {
            readTumTrajectory(tmp.path / "bad.txt");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const std::string where = (tmp.path / "bad.txt").string();
    EXPECT_NE(messageFor("# header\n0 1 2 3 0 0 0\n").find(where + ":2:"), std::string::npos);
    EXPECT_NE(messageFor("0 1 2 3 0 0 0 1\n1 1 2 nan 0 0 0 1\n").find(where + ":2:"), std::string::npos);
    EXPECT_NE(messageFor("0 1 2 3 0 0 0.5 0.5\n").find("quaternion"), std::string::npos);
    EXPECT_NE(messageFor("# only a comment\n").find("no poses"), std::string::npos);
    EXPECT_THROW(readTumTrajectory(tmp.path / "missing.txt"), InputError);
}
