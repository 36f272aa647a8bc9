#pragma once
/// @file TsdfIntegrator.h
/// @brief Truncated signed distance fusion of depth and colour into a Scene (paper section 4).
///
/// @code
/// Scene scene(0.006, 0.024);
/// TsdfIntegrator integrator(scene, FusionParams{});
/// for (...) integrator.integrate(frame);   // RgbdFrame from a SequenceReader
/// integrator.flush();                      // scene.weight and scene.color now hold the frames too
/// @endcode
///
/// While it fuses, the integrator keeps each voxel's weight and colour in a tree of its own, one
/// int64 a voxel (16-bit weight and RGB), and writes the scene's float "weight" and Vec3f "color"
/// grids in flush(): an update then reads and writes 12 bytes a voxel (sdf and record) instead
/// of 20. integrate() writes the signed distance directly. Call flush() before reading weights
/// or colours while the integrator lives; the destructor flushes what is left. A new integrator
/// starts from the weights and colours the scene holds, so fusion can go on in later sessions.
///
/// Each frame runs in two TBB-parallel passes:
/// 1. Allocation (internal/BandAllocation.h): each @c pixelStride block of depth pixels casts
///    one ray through its centre at the middle of its valid depths (two, at its nearest and
///    farthest, where they differ by more than the truncation: an occluding edge), sampled half a
///    brick apart from d - truncation to d + truncation; where the block's footprint exceeds a
///    brick (far away, low resolution) its pixels cast rays more densely. The 4^3 bricks those
///    samples fall in are the active voxels of a per-thread MaskTree at brick resolution (a sample
///    sets a bit in the accessor's cached leaf), whose union gives the band's leaves; they are
///    looked up in the sdf and record trees in parallel, and the missing ones allocated (sparse:
///    only leaves in the band exist).
/// 2. Integration (internal/IntegrationKernel.h): one task per run of leaves, in the mask tree's
///    order (neighbours in space, which keeps the leaf buffers and image rows they share in
///    cache); the marked bricks' voxels are projected into the depth image a brick column (4
///    voxels, one SIMD register) at a time, with incremental camera coordinates, and updated
///    without branches on which of them pass, with the Curless & Levoy running weighted average
///    D' = (W D + w d) / (W + w), W' = min(W + w, maxWeight), where the observation weight w is 1
///    in front of the measured surface and ramps linearly down to 0.05 one truncation behind it
///    (Curless & Levoy's ramp: behind the surface a depth sample says little).
/// The signed distance is projective: measured depth minus the voxel's depth along the optical
/// axis. Only voxels within one truncation of the measured surface are updated (farther behind
/// they are occluded; farther in front is free space, updated to +truncation only with
/// @c carveFreeSpace). Updated voxels become active (observed).

#include "vdbpaint/io/RgbdFrame.h"
#include "vdbpaint/scene/Scene.h"

#include <cstddef>
#include <memory>
#include <vector>

namespace vdbpaint {

struct FusionParams {
    double minDepth = 0.2;        ///< metres; nearer depth samples are ignored
    double maxDepth = 4.0;        ///< metres; farther depth samples are ignored
    float maxWeight = 128.0f;     ///< cap of the accumulated weight, so the model keeps adapting (1-255)
    bool integrateColor = true;   ///< fuse colour (when the frame has colour)
    int pixelStride = 4;          ///< allocation samples NxN pixel blocks once where their footprint allows (>= 1)
    /// Also update voxels of allocated leaves that lie more than one truncation in front of the
    /// measured surface (free space), erasing stale surfaces there. Off by default, as in
    /// vdbfusion: only the band |d - z| <= truncation is updated, which halves the memory traffic.
    bool carveFreeSpace = false;
};

struct IntegrationStats {
    size_t leaves = 0;          ///< leaves visited this frame
    size_t newLeaves = 0;       ///< leaves allocated this frame
    size_t bricks = 0;          ///< 4^3-voxel bricks of those leaves visited
    size_t voxelsUpdated = 0;   ///< voxels whose distance was updated
};

class TsdfIntegrator {
public:
    /// @throw InputError if @a params are inconsistent (minDepth >= maxDepth, stride < 1, maxWeight
    /// outside 1-255, ...). Reads the scene's weights and colours (a pass over its voxels).
    TsdfIntegrator(Scene& scene, const FusionParams& params);
    /// Flushes.
    ~TsdfIntegrator();
    TsdfIntegrator(const TsdfIntegrator&) = delete;
    TsdfIntegrator& operator=(const TsdfIntegrator&) = delete;

    /// Fuses one frame. @throw FrameError naming the frame if its depth is not CV_32FC1, the
    /// colour size differs from the depth size, or its size differs from the first frame's.
    /// @throw InputError if the principal point lies outside the image, or the frame's band alone
    /// would need more memory than memoryBudgetBytes() (core/MemoryBudget.h).
    IntegrationStats integrate(const RgbdFrame& frame);

    /// Writes the weights and colours integrated since the last flush into the scene's "weight"
    /// and "color" grids (the signed distance is written by integrate() itself). Call it before
    /// reading those grids while the integrator lives; the destructor calls it too.
    void flush();

private:
    Scene& mScene;
    FusionParams mParams;
    /// Weight and colour of every fused voxel, packed in one int64 (see the .cpp's record format).
    std::unique_ptr<openvdb::Int64Tree> mRecords;
    size_t mRecordLeaves = 0;
    std::vector<openvdb::Coord> mUnflushed; ///< leaf origins integrated since the last flush, repeats included
    bool mFlushAll = false; ///< more were integrated than mUnflushed lists
    cv::Size mImageSize;    ///< of the first frame: a sequence's intrinsics hold for one image size
};

} // namespace vdbpaint
