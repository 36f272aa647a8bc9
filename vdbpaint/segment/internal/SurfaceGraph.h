#pragma once
/// @file SurfaceGraph.h
/// @brief Internal: the graph of a scene's surface voxels (active sdf voxels with |sdf| <= one
/// voxel) and their 18 face and edge neighbours, with the crease-and-colour difference of an edge.
/// Shared by the segmentation (segment/SurfaceSegmentation.h) and the geodesic labels
/// (label/GeodesicLabels.h). Not part of the public API.

#include "vdbpaint/scene/Scene.h"

#include <algorithm>
#include <vector>

namespace vdbpaint::internal {

using IndexTree = openvdb::Int32Tree;
using IndexLeaf = IndexTree::LeafNodeType;

struct SurfaceVoxel {
    openvdb::Vec3f normal; ///< unit, or 0 where the gradient vanishes
    openvdb::Vec3f colour;
};

/// How unlike two neighbouring surface voxels are: (1 - n_i . n_j) c + colourWeight |a_i - a_j|,
/// with c = convexFactor on convex creases (the normals open away from each other along the
/// step, (n_j - n_i) . step > 0) and 1 on concave ones (Stein et al. 2014).
struct CreaseColourDifference {
    float colourWeight = 0.5f;
    float convexFactor = 0.25f;

    float operator()(const SurfaceVoxel& vi, const SurfaceVoxel& vj, const openvdb::Coord& step) const
    {
        const openvdb::Vec3f s(float(step.x()), float(step.y()), float(step.z()));
        const bool convex = (vj.normal - vi.normal).dot(s) > 0.0f;
        const float bend = std::max(0.0f, 1.0f - vi.normal.dot(vj.normal)) * (convex ? convexFactor : 1.0f);
        return bend + colourWeight * (vi.colour - vj.colour).length();
    }
};

/// The 18 face and edge neighbour offsets (the 8 corners would add 40 % more edges); with
/// @a forwardOnly, the 9 that come after the voxel, so that each edge is made once.
std::vector<openvdb::Coord> surfaceNeighbourOffsets(bool forwardOnly);

/// The surface voxels of @a scene, numbered in tree order: @a index (the sdf's topology) holds
/// each one's number and is inactive elsewhere; the result holds their normals and colours.
/// Numbers are contiguous within a leaf, in the order of the leaves. With @a normalRadius > 0,
/// each normal is smoothed as smoothSurfaceNormals does.
std::vector<SurfaceVoxel> numberSurfaceVoxels(const Scene& scene, IndexTree& index, int normalRadius = 0);

/// Replaces each voxel's normal by the normalised mean of the unit normals of the surface voxels
/// in the (2 @a radius + 1)^3 box around it (@a index as numberSurfaceVoxels made it). A point
/// scan's sdf gradient turns between neighbours even on a flat wall; the mean keeps that noise
/// from adding up along a path, while a crease keeps its full angle, spread over a few steps.
void smoothSurfaceNormals(const IndexTree& index, std::vector<SurfaceVoxel>& voxels, int radius);

} // namespace vdbpaint::internal
