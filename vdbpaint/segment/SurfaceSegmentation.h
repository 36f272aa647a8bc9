#pragma once
/// @file SurfaceSegmentation.h
/// @brief A geometric over-segmentation of a scene's surface voxels: the graph-based segmentation
/// of Felzenszwalb and Huttenlocher (2004) over the voxel graph, with edges weighted by normal and
/// colour differences, as ScanNet's annotation tool pre-segments its meshes.
///
/// @code
/// scene.segment = segmentSurface(scene, SegmentationParams{}); // "segment" Int32 grid, 0 = none
/// @endcode
///
/// The vertices are the surface voxels (active sdf voxels with |sdf| <= one voxel, those a brush
/// paints); the edges join each to its 18 face and edge neighbours among them. An edge's weight is
///   w = (1 - n_i . n_j) c + colourWeight |a_i - a_j|,
/// n the unit normal (the sdf gradient from observed voxels: bandSdfGradient), a the RGB colour (0..1), and c = 1 on concave creases but
/// @c convexFactor (< 1) on convex ones (Stein et al. 2014: objects meet the surfaces they stand on
/// in concave creases; their own edges are convex). The crease is convex when the normals open
/// away from each other along the edge, (n_j - n_i) . (p_j - p_i) > 0. Edges are merged in order of
/// weight when the weight is at most both components' internal difference plus k / size (the
/// paper's predicate, k = @c threshold); components smaller than @c minVoxels are then merged into
/// their cheapest neighbour. Segment ids are 1.. in the order of each segment's first voxel in the
/// tree (deterministic, whatever the thread count).

#include "vdbpaint/scene/Scene.h"

namespace vdbpaint {

struct SegmentationParams {
    double threshold = 0.05;     ///< k of the merge predicate (unitless, as w); larger: larger segments
    double colourWeight = 0.5;   ///< weight of the RGB difference (RGB units 0..1) against the normal term
    double convexFactor = 0.25;  ///< scale of the normal term on convex creases (1: no convexity cue)
    int minVoxels = 20;          ///< smaller components are merged into a neighbour
};

struct SegmentationStats {
    size_t surfaceVoxels = 0;
    size_t edges = 0;
    size_t segments = 0;
};

/// The "segment" grid: the segment id (>= 1) of every surface voxel, on the scene's transform.
/// TBB-parallel over the sdf's leaves. @throw InputError for out-of-range parameters.
openvdb::Int32Grid::Ptr segmentSurface(const Scene& scene, const SegmentationParams& params, SegmentationStats* stats = nullptr);

} // namespace vdbpaint
