#pragma once
/// @file Trajectory.h
/// @brief Camera trajectories in the TUM RGB-D benchmark's text format.
///
/// One pose a line, "t tx ty tz qx qy qz qw": a time (seconds, or a frame index), the camera
/// centre in the world and the camera-to-world rotation as a unit quaternion; '#' starts a comment.

#include "vdbpaint/core/Camera.h"

#include <filesystem>
#include <vector>

namespace vdbpaint {

struct StampedPose {
    double time = 0.0;              ///< seconds, or a frame index for layouts without timestamps
    Pose cameraToWorld = Pose::Identity();
};

using Trajectory = std::vector<StampedPose>;

/// Writes @a trajectory through a temporary file renamed over @a file (core/AtomicFile.h). Times
/// that are whole numbers are written without decimals.
/// @throw InputError naming the file when it cannot be written.
void writeTumTrajectory(const std::filesystem::path& file, const Trajectory& trajectory);

/// Writes one frame-NNNNNN.pose.txt per pose into folder @a dir (the 7-Scenes layout, which
/// `fuse` reads back), each atomically; NNNNNN is the pose's time when every time is a whole
/// number (frame indices), else its position in @a trajectory (TUM timestamps).
/// @throw InputError naming the file when one cannot be written.
void writeSevenScenesPoses(const std::filesystem::path& dir, const Trajectory& trajectory);

/// Reads a TUM trajectory; quaternions are normalised.
/// @throw InputError naming the file and line for an unreadable file, a line without 8 numbers,
///        a non-finite value or a quaternion far from unit length, and naming the file when it holds no pose.
Trajectory readTumTrajectory(const std::filesystem::path& file);

} // namespace vdbpaint
