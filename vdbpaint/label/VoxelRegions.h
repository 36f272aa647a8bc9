#pragma once
/// @file VoxelRegions.h
/// @brief Connected regions of marked voxels on a surface and the most interior voxel of each:
/// where a user puts a dab to fix a region. The paint suggestions and the simulated users share it.
///
/// The input is a key grid: its active voxels are the domain (the ground-truth voxels, the surface
/// voxels), those with a key > 0 are marked. A region is a connected set (26-connectivity) of
/// marked voxels with one key. Its border voxels are those with a 26-neighbour in the domain but
/// outside the region (an unmarked voxel, another region's), or outside the extent (optional: the
/// sdf's active voxels, so that the edges of the scanned surface are border too). On a surface
/// one or two voxels thick, "outside" has to mean along the surface: every voxel has empty space
/// beside it, but band voxels, which are in the extent. A voxel's depth is its chamfer distance
/// within the region to the nearest border voxel (face, edge and corner steps weigh 3, 4 and 5
/// thirds of a voxel: close to Euclidean, few ties). The interior voxel is the deepest, among
/// equals the nearest the region's centroid, then the smallest coordinate; a region without border
/// (a closed surface) takes the voxel nearest its centroid. Single-threaded and deterministic.

#include <openvdb/openvdb.h>

#include <cstddef>
#include <functional>
#include <vector>

namespace vdbpaint {

struct VoxelRegion {
    int key = 0;
    size_t voxels = 0;
    double weight = 0;       ///< sum of its voxels' weights (= voxels without a weight grid)
    openvdb::Coord interior; ///< the most interior eligible voxel
    double depth = 0;        ///< the interior voxel's distance to the border, voxels; 0 without border
};

/// The regions of @a keys, heaviest first (then larger, then by interior coordinate).
/// @param extent optional: outside its active voxels is border (see above).
/// @param weights optional per-voxel weights of the marked voxels (0 where inactive).
/// @param eligible optional: the interior voxel must be one it accepts (e.g. a voxel a brush can
/// paint); regions without an eligible voxel are left out.
std::vector<VoxelRegion> findVoxelRegions(const openvdb::Int32Grid& keys, const openvdb::FloatGrid* extent,
                                          const openvdb::FloatGrid* weights = nullptr,
                                          const std::function<bool(const openvdb::Coord&)>& eligible = {});

} // namespace vdbpaint
