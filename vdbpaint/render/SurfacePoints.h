#pragma once
/// @file SurfacePoints.h
/// @brief The fused surface in a camera's view as points with normals, straight from the
/// signed distance: one point per observed voxel near the zero crossing, no ray march.
///
/// @code
/// VisibleSurface surface; // keep it: its buffers are reused by the next extract()
/// for (const SurfacePoint& p : surface.extract(scene, camera, cameraToWorld, {0.2, 4.0}))
///     ... // world position on the surface, unit normal, voxel
/// @endcode
///
/// Each observed voxel within a band (kSurfaceBandVoxels) of the zero crossing (by its stored distance)
/// is moved onto it by one Newton step along its gradient (scene/SdfGradient.h, observed
/// neighbours only); the points sample the surface without gaps (the band is wider than a voxel
/// in every direction). Leaves outside the view's frustum are skipped whole, and points facing
/// away from the camera are dropped, as a ray cast would never hit them. Points are ordered by
/// leaf, then voxel: the same scene and camera give the same list whatever the thread count.
/// Cost is linear in the observed voxels in view, not in pixels (render/RayCaster.h marches
/// every pixel's ray).

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace vdbpaint {

namespace internal {
struct ViewFrustum;
}

/// Stored distances (voxels) within which an observed voxel becomes a surface point: enough for
/// tracking; a picture for people (SurfaceSplat.h) takes kPictureBandVoxels, whose extra points
/// close the gaps on grazing surfaces (the fused distance overstates oblique distances).
constexpr double kSurfaceBandVoxels = 0.75;
constexpr double kPictureBandVoxels = 1.0;

struct SurfacePoint {
    Eigen::Vector3f position; ///< world, metres, on the zero crossing
    Eigen::Vector3f normal;   ///< world, unit, towards free space (sdf > 0)
    openvdb::Coord voxel;     ///< the voxel it comes from (its labels)
    std::array<uint8_t, 3> colour{}; ///< the voxel's fused colour, RGB (black without a colour grid)
};

struct DepthRange {
    double min = 0.1;  ///< metres along the optical axis
    double max = 10.0; ///< metres along the optical axis
};

class VisibleSurface {
public:
    /// @a withColour false leaves SurfacePoint::colour black, without reading the colour grid
    /// (a tracker without a photometric term: the colour loads were the extraction's largest
    /// cache misses).
    explicit VisibleSurface(double bandVoxels = kSurfaceBandVoxels, bool withColour = true)
        : mBandVoxels(bandVoxels), mWithColour(withColour)
    {
    }

    /// The front-facing surface points of @a scene that may project into @a camera's image at
    /// @a cameraToWorld, within @a range; valid until the next call. Points are not tested for
    /// occlusion: a z-buffer does that. The buffers of the last call are refilled, not
    /// reallocated: a fresh allocation of every frame's points costs more in page faults than
    /// finding them.
    const std::vector<SurfacePoint>& extract(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld,
                                             const DepthRange& range);

    /// Every surface point of @a scene, whichever way it faces: for a view whose geometry does
    /// not change (a loaded volume being painted), extracted once and splatted from any camera
    /// (SurfaceSplat.h drops the points facing away).
    const std::vector<SurfacePoint>& extractAll(const Scene& scene);
    /// The points of the last extraction.
    const std::vector<SurfacePoint>& points() const { return mPoints; }

private:
    /// The points of the leaves @a view may see (all leaves when null), facing it (all when null).
    const std::vector<SurfacePoint>& collect(const Scene& scene, const internal::ViewFrustum* view);

    double mBandVoxels;
    bool mWithColour;
    std::vector<std::vector<SurfacePoint>> mChunks; ///< one list per fixed chunk of leaves
    std::vector<SurfacePoint> mPoints;              ///< the chunks' lists joined in order
};

} // namespace vdbpaint
