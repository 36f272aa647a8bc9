#pragma once
/// @file GeometricContext.h
/// @brief Where a voxel sits in its room, for the forest: the local shape of the surface around
/// it and its distance to the room's outline.
///
/// @code
/// const GeometricContext context(scene, estimateSceneFrame(scene));
/// std::vector<float> v(context.dimension());
/// context.values(ijk, v.data());
/// @endcode
///
/// Values (all in the scene frame: heights along up above the floor, metres):
///   for each block scale s (GeometricContextParams::blockLeaves: leaves of 8^3 voxels per side,
///   default 1, i.e. 16 cm at 2 cm voxels), from the surface voxels (active sdf,
///   |sdf| < voxel / 2, a non-degenerate bandSdfGradient) of the s^3 leaves centred on the voxel's
///   leaf, with covariance eigenvalues l1 >= l2 >= l3 of their positions:
///     [6s + 0] linearity (l1 - l2) / l1      [6s + 1] planarity (l2 - l3) / l1
///     [6s + 2] scattering l3 / l1            [6s + 3] |up . e3|, e3 the eigenvector of l3
///     [6s + 4] spread along up, metres       [6s + 5] mean of up . normal
///   (NaN when the block holds fewer than 3 surface voxels);
///   then, per voxel:
///     [6S]     horizontal distance to the outside of the room's footprint, metres (the surface
///              voxels projected on the floor plane in cells of footprintCell, closed by a disc of
///              closingRadius, holes filled, cv::distanceTransform): about 0 at the walls.
/// No value refers to the ceiling: scans often miss it, and its estimate differed by a metre
/// between two captures of one room.
/// The leaf blocks are computed once in the constructor (TBB-parallel over leaves), so a lookup
/// costs one accessor probe and a few multiplications. A scene without surface voxels gives NaN
/// everywhere. Deterministic. The object is a snapshot: rebuild it after the scene's sdf changes.

#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/scene/Scene.h"

#include <opencv2/core/mat.hpp>
#include <openvdb/openvdb.h>

#include <vector>

namespace vdbpaint {

namespace internal {
struct ContextSurface;
}

struct GeometricContextParams {
    /// Odd leaf counts per side of the shape blocks, 1..9. One leaf (16 cm at 2 cm voxels) by
    /// default: blocks of 3 and 5 leaves raised the forest on ScanNet rooms but cost the synthetic
    /// room's second rendering 0.04 (docs/learning.md).
    std::vector<int> blockLeaves{1};
    double footprintCell = 0.05;           ///< metres per footprint cell, > 0
    double closingRadius = 0.15;           ///< metres: gaps in the outline narrower than this are closed
};

class GeometricContext {
public:
    static constexpr int kShapeValues = 6; ///< values per block scale
    static constexpr int kRoomValues = 1;  ///< per-voxel values after the blocks

    /// @throw InputError for parameters out of range.
    GeometricContext(const Scene& scene, const SceneFrame& frame, GeometricContextParams params = {});

    int dimension() const { return kShapeValues * int(mParams.blockLeaves.size()) + kRoomValues; }
    /// Writes dimension() values for the voxel at index coordinates @a ijk.
    void values(const openvdb::Coord& ijk, float* out) const;
    /// The shape values of the leaf containing @a ijk (kShapeValues per scale), or nullptr outside
    /// the scene's leaves (then values() writes NaN for them).
    const float* leafShape(const openvdb::Coord& ijk) const;
    /// Room values of the voxel at index coordinates @a ijk.
    void roomValues(const openvdb::Coord& ijk, float* out) const;

private:
    void buildFootprint(const internal::ContextSurface& surface);
    void buildShapes(const internal::ContextSurface& surface);

    GeometricContextParams mParams;
    Eigen::Matrix3f mIndexToFrame;       ///< index -> (x, y, height above the floor), metres
    Eigen::Vector3f mFrameOffset;
    float mFootprintCell = 0.05f;
    openvdb::Int32Grid::Ptr mLeafIndex;  ///< voxel (leaf origin >> 3) -> row of mShape
    std::vector<float> mShape;           ///< per leaf: kShapeValues x scales
    cv::Mat mFootprintDistance;          ///< CV_32F metres, rows along the second horizontal axis
    float mFootprintOriginX = 0.0f, mFootprintOriginY = 0.0f;
};

} // namespace vdbpaint
