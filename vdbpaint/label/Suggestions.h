#pragma once
/// @file Suggestions.h
/// @brief Where painting would help most, from what the scene knows without ground truth: the
/// centres of the regions where the mean-field labels are least sure (for the viewer, and the
/// guided simulated user).
///
/// Over the surface voxels (active sdf voxels with |sdf| <= one voxel, as in UserLabels.h), a
/// voxel's uncertainty is 1 - (p1 - p2), the margin between its two most probable classes in Q
/// (scene.labelQ, ClassDistribution packing), and 1 (the most uncertain) where nothing is known:
/// no Q, or background (class 0) the most probable class. Where a forest_label grid exists and
/// its label differs from Q's, the uncertainty is 1 too. Voxels at least @c threshold uncertain
/// form regions (label/VoxelRegions.h: connected, each suggested at its most interior voxel),
/// ranked by total uncertainty. Voxels within @c radius of a user-labelled voxel count as known,
/// so a spot is never suggested where someone has already painted, and painting a suggestion
/// moves the next one away from it.

#include "vdbpaint/scene/Scene.h"

#include <cstddef>
#include <string>
#include <vector>

namespace vdbpaint {

struct SuggestionParams {
    double threshold = 0.5; ///< uncertainty (0..1) from which a voxel counts as uncertain
    double radius = 0.05;   ///< metres: around user labels nothing is suggested (a dab's radius)
};

struct Suggestion {
    openvdb::Coord ijk;       ///< the voxel to paint (index space)
    openvdb::Vec3d position;  ///< its centre, world metres
    double score = 0;         ///< total uncertainty of its region
    size_t voxels = 0;        ///< the region's surface voxels
    std::string why;          ///< e.g. "1234 uncertain surface voxels (total uncertainty 987.5), 6.2 voxels from their edge"
};

/// Up to @a count suggestions, the most uncertain region first. Deterministic.
/// @throw InputError for a threshold outside (0, 1] or a radius that is not positive.
std::vector<Suggestion> suggestPaintSpots(const Scene& scene, const SuggestionParams& params, size_t count);

} // namespace vdbpaint
