#pragma once
/// @file ModelMaps.h
/// @brief Internal: the model's point and normal pyramid for the ICP (PointToPlaneIcp.h), splatted
/// from the surface points of the fused volume in the camera's view (render/SurfacePoints.h).
/// Not part of the public API.
///
/// Level 0 shows the point render/SurfaceSplat.h chooses for each pixel: the point itself and
/// its normal, not the depth along the pixel's ray, so a point-to-plane distance to it is exact
/// wherever in the pixel it lies. Coarser
/// levels keep the nearest point of each 2x2 block. At full resolution, pixels on a depth edge
/// keep their point but lose their normal (no correspondence), as in the frame's own pyramid.

#include "vdbpaint/render/SurfaceSplat.h"
#include "vdbpaint/track/internal/PointMaps.h"

#include <vector>

namespace vdbpaint::internal {

class ModelSplatter {
public:
    /// @a levels levels of @a points seen from @a cameraToWorld: level 0 in @a camera's image,
    /// each next one halved (halveIntrinsics). @a voxelSize (metres) sizes the splats. Valid
    /// until the next call, whose buffers are the same.
    const std::vector<PointLevel>& splat(const std::vector<SurfacePoint>& points, const Intrinsics& camera,
                                         const Pose& cameraToWorld, double voxelSize, int levels);

    /// The intensity of the fused colour (in [0, 1]; NaN where no point) of each pixel of level 0
    /// of the last splat() of @a points (the same points).
    cv::Mat intensity(const std::vector<SurfacePoint>& points) const;

private:
    void resolve(PointLevel& level) const;

    SurfaceSplat mSplat;
    std::vector<PointLevel> mPyramid;
};

/// The depth image (CV_32FC1 metres, 0 = none) of a level's points.
cv::Mat levelDepth(const PointLevel& level);

} // namespace vdbpaint::internal
