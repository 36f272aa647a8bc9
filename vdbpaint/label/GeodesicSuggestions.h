#pragma once
/// @file GeodesicSuggestions.h
/// @brief Where to paint next, from the geodesic prior (label/GeodesicLabels.h): the largest
/// stretch of surface that is far, in path cost, from every user label, i.e. behind creases and
/// colour edges from everything painted, where the prior's guess is least founded.
///
/// @code
/// GeodesicPartition partition(scene, GeodesicParams{});
/// GeodesicSuggester suggester(scene, partition, GeodesicSuggestionParams{});
/// while (auto spot = suggester.next()) { paint(spot->position); suggester.cover(spot->position); }
/// @endcode
///
/// Over the surface voxels, those whose path cost to the nearest user label (or covered spot) is
/// at least @c threshold are unknown; they form regions (label/VoxelRegions.h, 26-connected), each
/// weighing the sum of its voxels' costs capped at @c cap (a voxel no path reaches weighs @c cap),
/// so large unknown areas and those behind strong edges come first. The suggestion is the heaviest
/// region's most interior voxel. Once no region has @c minVoxels voxels, the threshold halves
/// (down to a sixteenth), so that coverage goes on at a finer scale. cover() makes a ball around
/// a spot known, as a dab does, with an incremental Dijkstra (GeodesicPartition::addSeeds), so
/// successive suggestions spread over the scene. Deterministic.

#include "vdbpaint/label/GeodesicLabels.h"
#include "vdbpaint/label/VoxelRegions.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

struct Suggestion {
    openvdb::Coord ijk;      ///< the voxel to paint (index space)
    openvdb::Vec3d position; ///< its centre, world metres
    double score = 0;        ///< its region's weight
    size_t voxels = 0;       ///< the region's surface voxels
    std::string why;         ///< e.g. "1234 surface voxels at least 0.7 in path cost from every label (total 987.5), 6.2 voxels from their edge"
};

struct GeodesicSuggestionParams {
    double threshold = 0.7; ///< path cost (unitless, as GeodesicParams) from which surface counts as unknown, > 0
    double cap = 1.0;       ///< most a voxel weighs, >= threshold
    double radius = 0.05;   ///< metres: cover() makes this ball around a spot known, > 0
    size_t minVoxels = 2000; ///< surface voxels: while no region is this large, the threshold halves (down to 1/16); 0: never
};

/// @throw InputError naming the parameter when one is out of range.
void checkGeodesicSuggestionParams(const GeodesicSuggestionParams& params);

class GeodesicSuggester {
public:
    /// Path costs from @a scene's user labels now; @a partition must be built from @a scene's
    /// geometry, and both must outlive the suggester. @throw InputError as checkGeodesicSuggestionParams.
    GeodesicSuggester(const Scene& scene, const GeodesicPartition& partition, const GeodesicSuggestionParams& params);
    /// The best spot now; none when every surface voxel is within the threshold of something known.
    std::optional<Suggestion> next() const;
    /// The surface voxels a dab of the radius at @a position (world metres) paints
    /// (surfaceVoxelsUnder) count as known from now on: a dab there, or a spot the user passed over.
    void cover(const openvdb::Vec3d& position);

private:
    /// The regions of the voxels at least @a threshold from everything known, heaviest first.
    std::vector<VoxelRegion> unknownRegions(float threshold) const;

    const Scene& mScene;
    const GeodesicPartition& mPartition;
    GeodesicSuggestionParams mParams;
    std::vector<float> mDistances;
};

/// Up to @a count spots, each covered before the next is chosen (what a user painting them one
/// after the other is shown), on a partition built from @a scene with @a geodesic.
/// @throw InputError as checkGeodesicParams and checkGeodesicSuggestionParams.
std::vector<Suggestion> suggestGeodesicSpots(const Scene& scene, const GeodesicParams& geodesic, const GeodesicSuggestionParams& params,
                                             size_t count);

} // namespace vdbpaint
