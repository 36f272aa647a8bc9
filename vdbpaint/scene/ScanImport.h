#pragma once
/// @file ScanImport.h
/// @brief An existing scan (point cloud or triangle mesh) as the grids fusion makes.
///
/// @code
/// Scene scene = importScan(readPly("scan.ply"), ImportParams{});   // 2 cm voxels, 8 cm band
/// scene.save("scene.vdb");
/// @endcode
///
/// The result is a Scene like fusion's: "sdf" (metres, positive on the side the normals point to,
/// clamped to +-truncation, active = observed), "weight" (sum of observation weights), "color"
/// (when the scan has colours), and "gt_label" / "gt_instance" when it has labels / instances.
///
/// Algorithm:
/// 1. Normals, per vertex: the file's where finite and non-zero; else the area-weighted normal of
///    the vertex's faces (counter-clockwise = front); else the direction of least spread of its
///    @c normalNeighbours nearest vertices (PCA over a nanoflann kd-tree), turned towards the
///    viewpoint. The viewpoint defaults to the centre of the scan's bounding box: a room scan is
///    seen from inside (an object scanned from outside gets inward normals unless the file has
///    normals or faces).
/// 2. Samples: every vertex; on a mesh also points at most voxel/2 apart inside every triangle
///    (rows parallel to its longest edge) and along every edge (once, though two faces share it),
///    so that triangles larger than a voxel leave no holes. Inside points carry the face normal
///    (turned to agree with its corners'), edge points their ends' normals interpolated; colours
///    are interpolated, labels and instances are those of the nearest corner.
/// 3. Signed distance: each sample p with unit normal n observes a small flat patch. A voxel
///    centre x within kSupportVoxels of p across n and one truncation along n gets the
///    observation n.(x - p) with weight exp(-|x - p|^2 / (2 s^2)), s = kSigmaVoxels. Per voxel:
///    sdf = weighted mean of the observations (clamped to +-truncation), colour = weighted mean
///    of the samples' colours, weight = the sum of the weights. The weight falls with the full
///    distance, not only across: where the patches of two surfaces overlap (a corner, a thin
///    wall) the nearer one dominates, while for one flat surface the mean stays exact at any
///    distance (the along-normal factor is common to all its samples).
/// 4. Ground truth: each sample with a label > 0 votes for the voxel whose centre is nearest
///    (Transform::worldToIndexCellCentered); per voxel the most votes win, ties go to the smaller
///    id; the same for instances (> 0). Labels <= 0 (unlabeled, or -1 "ignore") are not written.
///
/// Step 3 runs leaf by leaf: samples are bucketed by the 8^3 leaf they lie in; every leaf their
/// band can reach is filled by one TBB task from the samples of the neighbouring leaves, visited
/// in a fixed order, into leaves of its own; the leaves are then added to the trees. The output
/// is the same for any number of threads. Cost: about 160 voxel updates per sample, so a point
/// cloud costs little (ScanNet scene0000_00, 81 k points: 0.3-0.7 s on 2 shared cores) and a
/// fine mesh more (the 1.2 M-triangle mesh `export` makes of that scene: 3.7 M extra samples,
/// 7-14 s).

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>

#include <optional>

namespace vdbpaint {

struct ImportParams {
    double voxelSize = 0.02;     ///< voxel edge, metres (2 cm suits scans with points 1-3 cm apart)
    double truncation = 0.08;    ///< truncation, metres: 1 to 12 voxels (4 voxels by default)
    std::optional<Eigen::Vector3d> viewpoint; ///< metres; estimated normals face it (default: bounding box centre)
    int normalNeighbours = 16;   ///< nearest vertices a PCA normal is estimated from (3 to kMaxNormalNeighbours)
};

/// More neighbours than this smooth a normal over far more than a patch, and cost minutes per
/// scan (each of n points searches k neighbours).
constexpr int kMaxNormalNeighbours = 1000;

/// @throw InputError when the scan has no points, its attribute arrays differ in length from its
/// points, a triangle refers to a missing vertex, the parameters are out of range, or the scan is
/// too large for the voxel size.
Scene importScan(const ScanData& scan, const ImportParams& params);

/// Splats @a scan onto @a scene's voxels (its voxel size, truncation and transform, any
/// translation included; @a params' voxelSize and truncation are not used) and merges it with what
/// the scene observed: per voxel the weighted means of sdf and colour, weights summed, as if the
/// scene's observations and the scan's samples had been splatted together (exactly so for a scene
/// imported from a scan, away from the +-truncation clamp). Ground truth is added where the scene
/// has none; labels, user labels and every other grid are kept, and new voxels are unlabelled.
/// @throw InputError as importScan does.
void importScanInto(const ScanData& scan, ImportParams params, Scene& scene);

namespace internal {

/// Reach of a sample's patch across its normal, voxels: gaps up to 5 voxels wide between points
/// are bridged (on ScanNet at 2 cm, 2 voxels left 4 % of a view's pixels as holes, 2.5 voxels 1 %).
constexpr double kSupportVoxels = 2.5;
/// Width of the Gaussian weight, voxels: the nearest samples dominate a voxel, and a patch's rim
/// (weight exp(-3.1) there) fades out.
constexpr double kSigmaVoxels = 1.0;

/// One oriented surface point the signed distance is made from.
struct SurfaceSample {
    Eigen::Vector3f position;  ///< metres
    Eigen::Vector3f normal;    ///< unit
    Eigen::Vector3f color;     ///< RGB 0..1 (0 without colours)
    int32_t label = 0;
    int32_t instance = 0;
};

/// Unit normals of the vertices of @a scan as step 1 above describes.
std::vector<Eigen::Vector3f> vertexNormals(const ScanData& scan, const Eigen::Vector3f& viewpoint, int neighbours);

/// The vertices with @a normals, then the points sampled on the triangles at most @a spacing
/// (metres) apart, as step 2 above describes.
std::vector<SurfaceSample> surfaceSamples(const ScanData& scan, const std::vector<Eigen::Vector3f>& normals, double spacing);

} // namespace internal

} // namespace vdbpaint
