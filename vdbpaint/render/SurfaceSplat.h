#pragma once
/// @file SurfaceSplat.h
/// @brief Which surface point (SurfacePoints.h) each pixel of a camera's image shows: the fused
/// surface rendered by splatting its points, linear in the points, with no ray march.
///
/// @code
/// VisibleSurface surface;
/// SurfaceSplat splat;
/// splat.render(surface.extract(scene, camera, pose, range), camera, pose, scene.voxelSize());
/// if (const auto i = splat.pointAt(u, v)) ... splat.inCamera()[*i] ... // camera-frame point
/// @endcode
///
/// Each point covers the pixels its voxel's face spans at its depth, at least the nearest one (a
/// wider splat would spill a near surface over the one behind it). A first pass finds each
/// pixel's nearest point (a z-buffer); a second keeps, of the points within kSameSurfaceVoxels
/// behind it (the same surface), the one projecting nearest the pixel's centre: taking the
/// nearest would favour the noise towards the camera. Ties go to the earlier point, so the image
/// does not depend on the thread count. The buffers are kept for the next render().

#include "vdbpaint/render/RayCaster.h"
#include "vdbpaint/render/SurfacePoints.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace vdbpaint {

/// Points within this many voxels behind a pixel's nearest belong to its surface.
constexpr double kSameSurfaceVoxels = 2.0;

class SurfaceSplat {
public:
    /// Splats @a points seen from @a cameraToWorld into @a camera's image; @a voxelSize (metres)
    /// sizes the splats. Points behind the camera or facing away from it are left out.
    void render(const std::vector<SurfacePoint>& points, const Intrinsics& camera, const Pose& cameraToWorld,
                double voxelSize);

    /// The index (into the rendered points) of the point pixel (@a u, @a v) shows, if any.
    /// Inline: the views call it for every pixel.
    std::optional<size_t> pointAt(int u, int v) const
    {
        if (u < 0 || v < 0 || u >= mCamera.width || v >= mCamera.height) return std::nullopt;
        const uint64_t k = mCentred[size_t(v) * size_t(mCamera.width) + size_t(u)].load(std::memory_order_relaxed);
        if (k == kEmpty) return std::nullopt;
        return size_t(k & 0xffffffffu);
    }
    /// The rendered points and their normals in the camera's frame (x right, y down, z forward).
    const std::vector<Eigen::Vector3f>& inCamera() const { return mInCamera; }
    const std::vector<Eigen::Vector3f>& normalsInCamera() const { return mNormals; }
    const Intrinsics& camera() const { return mCamera; }

    /// The rendered image as a ray cast gives it (RayCaster.h): depth (of each pixel's point),
    /// world normals and the fused colour of each point's voxel; no labels. @a points are those
    /// of the last render().
    RenderedView renderedView(const std::vector<SurfacePoint>& points) const;

private:
    /// The points in the camera's frame and where each lands in the image (@a voxelSize sizes the splats).
    void project(const std::vector<SurfacePoint>& points, const Pose& cameraToWorld, double voxelSize);
    /// Calls @a function(footprint, point index, pixel, squared offset from the pixel's centre)
    /// for each pixel of each splat.
    template <typename SplatFunction>
    void forEachSplat(const SplatFunction& function) const;

    /// Where a point lands: its image position and the pixels its voxel covers, columns
    /// [x0, x1] and rows [y0, y1] (empty, x0 > x1, for a point behind the camera, facing away or
    /// outside the image).
    struct Footprint {
        float u, v, depth;
        int32_t x0, x1, y0, y1;
    };

    static constexpr uint64_t kEmpty = ~uint64_t(0); ///< a pixel without a point

    Intrinsics mCamera;
    std::vector<Eigen::Vector3f> mInCamera, mNormals;
    std::vector<Footprint> mFootprints;
    std::unique_ptr<std::atomic<uint32_t>[]> mNearest; ///< the z-buffer: the nearest depth's bits (no index: only the depth is used)
    std::unique_ptr<std::atomic<uint64_t>[]> mCentred; ///< the chosen point: offset and point index
    size_t mPixels = 0;
};

} // namespace vdbpaint
