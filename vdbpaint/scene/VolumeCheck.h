#pragma once
/// @file VolumeCheck.h
/// @brief Checking a vdbpaint volume's grids when it is loaded, so that garbage (non-finite
/// distances, a rotated or mismatched transform, labels outside the class table, a damaged body)
/// is refused with the file and the grid named, instead of failing later without either.
///
/// @code
/// for (const std::string& problem : volumeProblems(*grids, *meta)) std::puts(problem.c_str());
/// @endcode
///
/// The checks, per grid a scene uses ("sdf", "weight", "color", the Int32 label grids, "label_q"):
/// - the expected value type (sdf and weight float, color Vec3f, labels Int32, label_q Int64);
/// - sdf: a uniform, axis-aligned, positive scale with any finite translation (every operator
///   maps through Scene::indexOrigin() and the voxel size), a voxel size vdbpaint accepts, a
///   positive finite background; every other grid on the same transform;
/// - values: sdf and colour finite, weights finite and >= 0, label / user_label / forest_label ids
///   in the class table, segment ids >= 0, label_source values 0-3, label_q's packed classes in
///   the table with probabilities summing to at most 1;
/// - the checksum: volumes vdbpaint writes carry "vdbpaint_checksum" file metadata, a hash of
///   every grid's active topology and values; a grid whose hash differs was damaged after the
///   save (VDB itself has no checksum, and most flipped bytes load without error).

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace vdbpaint {

/// Every problem found, each "grid '<name>': <problem>" (or a file-level one); empty when none.
std::vector<std::string> volumeProblems(const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta);

/// Why vdbpaint cannot use @a t as a scene's transform (rotated, sheared, non-uniform, mirrored,
/// frustum, a voxel size out of range, a translation that is not finite); empty when it can.
std::string transformProblem(const openvdb::math::Transform& t);

/// The "vdbpaint_checksum" text of @a grids: "<name>:<16 hex digits>" per grid, comma-separated.
std::string volumeChecksum(const openvdb::GridPtrVec& grids);

} // namespace vdbpaint
