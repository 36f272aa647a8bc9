#pragma once
/// @file SurfaceView.h
/// @brief What one camera sees of a scene, kept per pixel, so that labels changing under a still
/// camera are recoloured without ray-casting again (the viewer's G-buffer), and the brush can ask
/// which voxels are visible.
///
/// @code
/// SurfaceView view(scene, camera, pose);          // one ray-cast (rayCast), at 1 / scale resolution
/// cv::Mat rgb = view.compose(scene, DisplayMode::Blend, {});   // after every mean-field step
/// if (auto hit = view.pick(u, v)) ...             // the surface point under a window pixel
/// paintUserLabels(scene, id, r, {*hit}, view.visibleVoxels(scene));
/// @endcode
///
/// Per pixel it keeps the fused colour, a Lambert shade from the surface normal, the depth, a
/// pointer to the voxel's packed Q value (scene.labelQ) nearest to the hit and that voxel's
/// segment id (scene.segment, when the scene has one) and label source (scene.labelSource, likewise,
/// as it was at the last relink()): compose() reads the current MPM class
/// (eq. 13) through the pointer, so recolouring costs one load per pixel. The pointers
/// stay valid while the topology of scene.labelQ is unchanged; after fusion, a solver refresh or
/// anything else that may add or remove Q leaves, call relink().

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/render/DisplayMode.h"
#include "vdbpaint/render/RayCaster.h"
#include "vdbpaint/scene/Scene.h"

#include <opencv2/core.hpp>

#include <bitset>
#include <functional>
#include <optional>
#include <vector>

namespace vdbpaint {


class SurfaceView {
public:
    /// Ray-casts @a scene from @a cameraToWorld. @a scale >= 1 divides the resolution (a coarser
    /// level of detail while the camera moves); compose() still returns the full size.
    /// Reads only the sdf and colour grids when @a link is false (relink() then reads Q), so it may
    /// run on another thread while the caller's mean-field changes Q.
    SurfaceView(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld, int scale = 1,
                const RayCastOptions& options = {}, bool link = true);
    /// The view of an image already rendered at @a camera's resolution (depth, normal and colour
    /// images, as SurfaceSplat::renderedView gives them).
    SurfaceView(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld, const RenderedView& rendered,
                bool link = true);

    const Intrinsics& camera() const { return mCamera; }    ///< full resolution
    const Pose& cameraToWorld() const { return mPose; }
    int scale() const { return mScale; }
    const RayCastOptions& range() const { return mRange; } ///< the depth range it was cast with
    /// Pixels that see the surface.
    size_t surfacePixels() const { return mSurfacePixels; }

    /// Re-resolves the per-pixel Q pointers, segment ids and label sources (after scene.labelQ
    /// changed topology, scene.segment was made, or scene.labelSource was updated).
    void relink(const Scene& scene);

    /// The full-size RGB image: @a mode over the surface, black elsewhere. Classes set in
    /// @a hidden show their colour instead of their label.
    cv::Mat compose(const Scene& scene, DisplayMode mode, const std::bitset<256>& hidden) const;

    /// The surface point (world metres) seen at full-resolution pixel (@a u, @a v) (x right, y
    /// down), or nothing when that pixel sees no surface.
    std::optional<Eigen::Vector3d> pick(double u, double v) const;

    /// Whether the voxel at @a ijk is on the surface this view shows: it projects into the image
    /// within @a tolerance metres of the depth seen there, and its signed-distance gradient faces
    /// the camera (so the far side of a thin object is not visible).
    bool sees(const Scene& scene, const openvdb::Coord& ijk, double tolerance) const;
    /// sees() as a brush filter (see paintUserLabels), with a tolerance of
    /// kBrushDepthToleranceVoxels voxels.
    std::function<bool(const openvdb::Coord&)> visibleVoxels(const Scene& scene) const;

    /// visibleVoxels()' depth tolerance, voxels: the band voxels around the surface seen at a
    /// pixel lie up to about a voxel in front of or behind its depth, more on oblique surfaces;
    /// a surface more than a couple of voxels behind it is another one.
    static constexpr double kBrushDepthToleranceVoxels = 2.5;

private:
    /// Keeps the depth and colour of @a rendered (at mLow) and shades it.
    void adopt(const Scene& scene, const RenderedView& rendered, bool link);

    Intrinsics mCamera, mLow; ///< full and ray-cast resolution
    Pose mPose;
    RayCastOptions mRange;
    int mScale;
    size_t mSurfacePixels = 0;
    cv::Mat mDepth;  ///< CV_32FC1 at mLow, metres along the optical axis, 0 = no surface
    cv::Mat mColour; ///< CV_8UC3 at mLow
    cv::Mat mShade;  ///< CV_8UC1 at mLow, Lambert shade 0..255
    std::vector<const int64_t*> mQ; ///< at mLow, row-major; nullptr where no Q
    std::vector<int32_t> mSegment;  ///< at mLow, row-major, 0 where none; empty without scene.segment
    std::vector<uint8_t> mSource;   ///< at mLow, row-major, LabelSource values; empty without scene.labelSource
};

} // namespace vdbpaint
