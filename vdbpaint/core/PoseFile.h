#pragma once
/// @file PoseFile.h
/// @brief Writing the 7-Scenes pose file that core/Camera.h's readPoseFile reads.

#include "vdbpaint/core/Camera.h"

#include <string>

namespace vdbpaint {

/// The text of a frame-NNNNNN.pose.txt: the camera-to-world matrix, row-major, four rows of four
/// numbers with 10 significant digits.
std::string poseFileText(const Pose& cameraToWorld);

} // namespace vdbpaint
