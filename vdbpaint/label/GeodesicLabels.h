#pragma once
/// @file GeodesicLabels.h
/// @brief Every surface voxel takes the class of the user label it is nearest to along the
/// surface, where a step costs what it crosses: labels spread freely within an object and meet
/// at creases and colour edges (a seeded, edge-weighted geodesic partition of the surface).
///
/// @code
/// openvdb::Int32Grid::Ptr labels = geodesicLabels(scene, GeodesicParams{}); // surface voxels only
/// @endcode
///
/// The graph is the segmentation's (segment/internal/SurfaceGraph.h): surface voxels, |sdf| <= one
/// voxel, and their 18 face and edge neighbours. A step from voxel i to its neighbour j costs
///   lengthCost |o| + max(0, c angle(n_i, n_j) + colourWeight |a_i - a_j| - tolerance),
/// |o| the step in voxels, the angle between the unit normals (each the mean of the surface
/// voxels' normals within normalRadius voxels) in radians, c = convexFactor on
/// convex creases and 1 on concave ones (Stein et al. 2014), a the RGB colour (0..1). The angle,
/// unlike 1 - n_i . n_j, costs a crease the same however the scan rounds it; the tolerance keeps
/// the scan's noise from adding up along a path, so that distance within an object costs little.
/// The seeds are the surface voxels with a user label; a multi-source Dijkstra gives every voxel a
/// path reaches the class of its cheapest seed. The result does not depend on the thread count.

#include "vdbpaint/label/Unary.h"
#include "vdbpaint/scene/Scene.h"

#include <memory>
#include <vector>

namespace vdbpaint {

struct GeodesicParams {
    double lengthCost = 0.001;  ///< cost of a one-voxel step between identical voxels
    double tolerance = 0.02;    ///< differences up to this cost nothing (noise); unitless, as the cost
    double colourWeight = 0.5;  ///< weight of the RGB difference (RGB units 0..1) against the angle (radians)
    double convexFactor = 0.5;  ///< scale of the angle on convex creases (1: no convexity cue)
    int normalRadius = 2;       ///< voxels: normals are averaged over the surface voxels in this box radius (0: none), 0..4
};

struct GeodesicStats {
    size_t surfaceVoxels = 0;
    size_t seeds = 0;   ///< surface voxels with a user label
    size_t reached = 0; ///< surface voxels given a class (seeds included)
};

/// @throw InputError naming the parameter when one is out of range.
void checkGeodesicParams(const GeodesicParams& params);

namespace internal {
struct SurfaceAdjacency;
}

/// The surface graph of a scene and its step costs, built once (they depend on the geometry and
/// colours only), and the partition the scene's user labels give on it, as often as they change.
class GeodesicPartition {
public:
    /// @throw InputError as checkGeodesicParams.
    GeodesicPartition(const Scene& scene, const GeodesicParams& params);
    ~GeodesicPartition();
    /// The class of the cheapest user label (scene.userLabel) for every surface voxel a path
    /// reaches, active there; inactive and 0 elsewhere. @a scene must have the geometry the
    /// partition was built from.
    openvdb::Int32Grid::Ptr labels(const Scene& scene, GeodesicStats* stats = nullptr) const;

    /// Each surface voxel's path cost to its cheapest user label, by voxel number (numbers());
    /// infinity where no path reaches.
    std::vector<float> distances(const Scene& scene) const;
    /// Lowers @a distances (from distances()) to what they are once the surface voxels @a seeds
    /// (numbers) are labelled too: a Dijkstra from the new seeds alone, exact, since a
    /// multi-source distance is the least over the sources.
    void addSeeds(std::vector<float>& distances, const std::vector<uint32_t>& seeds) const;
    /// Each surface voxel's number, active on the surface voxels only.
    const openvdb::Int32Grid& numbers() const { return *mIndex; }

private:
    openvdb::Int32Grid::Ptr mIndex; ///< each surface voxel's number, inactive elsewhere
    size_t mVoxels = 0;
    std::unique_ptr<internal::SurfaceAdjacency> mGraph;
};

/// GeodesicPartition(scene, params).labels(scene, stats): TBB-parallel over the sdf's leaves but
/// for the Dijkstra itself.
openvdb::Int32Grid::Ptr geodesicLabels(const Scene& scene, const GeodesicParams& params, GeodesicStats* stats = nullptr);

/// The unaries of a geodesic prior: each voxel active in @a labels costs 0 for its class and
/// @a cost (-log of a probability, e.g. 2) for every other class, background included.
std::shared_ptr<const UnarySource> geodesicUnary(openvdb::Int32Grid::ConstPtr labels, float cost);

} // namespace vdbpaint
