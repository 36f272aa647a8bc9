#pragma once
/// @file IntegrationKernel.h
/// @brief Internal: the per-leaf update of signed distance, weight and colour from one frame
/// (pass 2 of TsdfIntegrator::integrate). Not part of the public API; include TsdfIntegrator.h
/// instead.

#include <Eigen/Core>

#include "vdbpaint/fusion/internal/Bricks.h"

#include <cstddef>
#include <cstdint>

namespace vdbpaint::internal {

/// A frame as the kernel reads it, in float.
struct KernelFrame {
    Eigen::Matrix3f rotation;       ///< world -> camera
    Eigen::Vector3f translation;    ///< world -> camera, metres
    Eigen::Matrix3f toPixel;        ///< the camera matrix K: K p = (u z, v z, z) for camera point p
    int width = 0, height = 0;      ///< image size, pixels
    const float* depth = nullptr;   ///< width x height depths along the optical axis, metres, rows contiguous
    const uint8_t* color = nullptr; ///< width x height RGB, 8 bits a channel, or null: colour is not fused
    float minDepth = 0, maxDepth = 0; ///< metres: other depths are not measurements
    float maxWeight = 0;            ///< cap of a voxel's accumulated weight
    float voxelSize = 0;            ///< metres
    float truncation = 0;           ///< metres
    /// Metres: voxels farther than this in front of the measured surface keep their values.
    float farthestFront = 0;
};

/// A band leaf's bricks, with the sdf and record leaves holding its voxels.
struct LeafSet {
    uint8_t bricks; ///< as BandLeaf::bricks
    LeafT* sdf;
    RecordLeafT* records;
};

/// Updates the voxels of @a leaf's marked bricks from @a frame with the Curless & Levoy running
/// weighted average, and marks them active. Returns how many were updated. Built for AVX2 + FMA
/// and for the baseline where GCC targets x86-64; the loader picks what the CPU runs.
size_t integrateLeaf(const LeafSet& leaf, const KernelFrame& frame);

} // namespace vdbpaint::internal
