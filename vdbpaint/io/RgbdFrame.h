#pragma once
/// @file RgbdFrame.h
/// @brief One registered depth + colour frame with its camera, as every reader produces it.

#include "vdbpaint/core/Camera.h"

#include <opencv2/core.hpp>

#include <string>

namespace vdbpaint {

struct RgbdFrame {
    cv::Mat depth;          ///< CV_32FC1, metres along the optical axis; 0 = invalid
    cv::Mat color;          ///< CV_8UC3 in RGB order (not OpenCV's BGR), same size as depth; may be empty
    Intrinsics intrinsics;  ///< of the depth image (colour is assumed registered to it)
    Pose cameraToWorld = Pose::Identity();
    std::string name;       ///< the depth file's path, used in messages
};

} // namespace vdbpaint
