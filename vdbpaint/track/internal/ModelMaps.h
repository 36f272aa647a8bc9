#pragma once
/// @file ModelMaps.h
/// @brief Internal: the model's point and normal pyramid for the ICP (PointToPlaneIcp.h), splatted
/// from the surface points of the fused volume in the camera's view (render/SurfacePoints.h).
/// Not part of the public API.
///
/// Each point covers the pixels its voxel's face spans at its depth, at least one. A first pass
/// finds each pixel's nearest point (a z-buffer); a second keeps, of the points within two voxels
/// behind it (the same surface), the one projecting nearest the pixel's centre: taking the
/// nearest would favour the noise towards the camera. Ties go to the earlier point: the maps do
/// not depend on the thread count. A pixel holds the point itself and its normal, not the depth along the
/// pixel's ray: a point-to-plane distance to it is exact wherever in the pixel it lies. Coarser
/// levels keep the nearest point of each 2x2 block. At full resolution, pixels on a depth edge
/// keep their point but lose their normal (no correspondence), as in the frame's own pyramid.

#include "vdbpaint/render/SurfacePoints.h"
#include "vdbpaint/track/internal/PointMaps.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace vdbpaint::internal {

class ModelSplatter {
public:
    /// @a levels levels of @a points seen from @a cameraToWorld: level 0 in @a camera's image,
    /// each next one halved (halveIntrinsics). @a voxelSize (metres) sizes the splats. Valid
    /// until the next call, whose buffers are the same.
    const std::vector<PointLevel>& splat(const std::vector<SurfacePoint>& points, const Intrinsics& camera,
                                         const Pose& cameraToWorld, double voxelSize, int levels);

private:
    void project(const std::vector<SurfacePoint>& points, const Pose& cameraToWorld);
    /// Calls @a function(point, pixel, squared offset from the pixel's centre) for each pixel of each splat.
    template <typename SplatFunction>
    void forEachSplat(const Intrinsics& k, double voxelSize, const SplatFunction& function) const;
    void fillKeys(const Intrinsics& k, double voxelSize);
    void resolve(PointLevel& level) const;

    std::vector<Eigen::Vector3f> mInCamera, mNormals; ///< the points in the camera's frame
    std::unique_ptr<std::atomic<uint64_t>[]> mNearest; ///< level 0's z-buffer: depth and point index
    std::unique_ptr<std::atomic<uint64_t>[]> mCentred; ///< the chosen point: offset and point index
    size_t mKeyCount = 0;
    std::vector<PointLevel> mPyramid;
};

/// The depth image (CV_32FC1 metres, 0 = none) of a level's points.
cv::Mat levelDepth(const PointLevel& level);

} // namespace vdbpaint::internal
