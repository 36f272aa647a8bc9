#pragma once
// What the tracking tests of the CLI (cli/TestTrackCli.cpp) and of the viewer
// (viewer/TestViewerTracking.cpp) share: a sequence rendered from the built-in room, its poses
// removed, damaged depth images, and the comparison of a tracked trajectory with the rendered one.
#include "vdbpaint/track/Trajectory.h"
#include "vdbpaint/track/TrajectoryError.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace vdbpaint::test {

/// 240 frames round the orbit (1.5 degrees and 4.5 cm apart) into folder seq; the tests use the first few.
inline constexpr const char* kTrackingSample = "sample -o seq --frames 240 --size 160x120";

/// Removes the frame-NNNNNN.pose.txt files of @a seq: a sequence without poses.
inline void removePoses(const std::filesystem::path& seq)
{
    for (const auto& entry : std::filesystem::directory_iterator(seq))
        if (entry.path().string().size() > 9 && entry.path().string().rfind(".pose.txt") == entry.path().string().size() - 9)
            std::filesystem::remove(entry.path());
}

inline void writeDepth(const std::filesystem::path& file, const cv::Mat& millimetres)
{
    ASSERT_TRUE(cv::imwrite(file.string(), millimetres));
}

struct PoseDifference {
    double metres = 0.0, degrees = 0.0;
};

/// The largest difference between @a tracked and @a rendered over the frames both list: of the
/// positions after the rigid motion that best aligns the tracked ones to the rendered ones (as
/// the absolute trajectory error does: a tracked trajectory starts in a world of its own), and of
/// the rotations from the first common frame (a short arc of positions fixes the alignment's
/// rotation poorly).
inline PoseDifference largestDifference(const Trajectory& tracked, const Trajectory& rendered)
{
    std::vector<std::pair<Pose, Pose>> pairs;
    std::vector<Eigen::Vector3d> from, to;
    for (const StampedPose& t : tracked) {
        const auto r = std::find_if(rendered.begin(), rendered.end(), [&](const StampedPose& p) { return p.time == t.time; });
        if (r == rendered.end()) continue;
        pairs.emplace_back(t.cameraToWorld, r->cameraToWorld);
        from.push_back(t.cameraToWorld.translation());
        to.push_back(r->cameraToWorld.translation());
    }
    const Pose alignment = bestRigidAlignment(from, to);
    PoseDifference worst;
    for (size_t i = 0; i < pairs.size(); ++i) {
        worst.metres = std::max(worst.metres, (alignment * from[i] - to[i]).norm());
        const Eigen::Matrix3d trackedTurn = pairs[0].first.linear().transpose() * pairs[i].first.linear();
        const Eigen::Matrix3d renderedTurn = pairs[0].second.linear().transpose() * pairs[i].second.linear();
        const double degrees = Eigen::AngleAxisd(renderedTurn.transpose() * trackedTurn).angle() * 180.0 / M_PI;
        worst.degrees = std::max(worst.degrees, degrees);
    }
    return worst;
}

} // namespace vdbpaint::test
