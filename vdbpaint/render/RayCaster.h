#pragma once
/// @file RayCaster.h
/// @brief Ray-casts a Scene from a camera into depth, normal, colour and label images.
///
/// Rays march through the signed distance, skipping absent leaves, with steps bounded by the
/// stored distance; a hit is a change from an observed positive to an observed negative value,
/// refined by a secant step on trilinear samples. Entering the band from behind (an observed
/// negative value right after unobserved space) is not a hit, so the unobserved back of the band
/// never shows. TBB-parallel over image rows.

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/scene/Scene.h"

#include <opencv2/core.hpp>

namespace vdbpaint {

struct RayCastOptions {
    double minDepth = 0.1;  ///< metres along the optical axis
    double maxDepth = 10.0; ///< metres along the optical axis
};

struct RenderedView {
    cv::Mat depth;    ///< CV_32FC1 metres along the optical axis, 0 = no surface
    cv::Mat normal;   ///< CV_8UC3 RGB, world normal n mapped to (n + 1) / 2, black = no surface
    cv::Mat color;    ///< CV_8UC3 RGB fused colour, black = no surface
    cv::Mat labelIds; ///< CV_32SC1 class id at the surface (0 without labels or no surface)
    cv::Mat label;    ///< CV_8UC3 RGB colours from scene.classes (defaultClassColor for ids not in it), black = no surface
};

/// @param labels optional Int32 label grid over the scene's transform (nullptr: all 0)
RenderedView rayCast(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld,
                     const openvdb::Int32Grid* labels = nullptr, const RayCastOptions& options = {});

} // namespace vdbpaint
