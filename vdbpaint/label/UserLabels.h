#pragma once
/// @file UserLabels.h
/// @brief Brush edits of the "user_label" grid, each reversible (undo/redo).
///
/// A surface voxel is an active voxel of the scene's sdf with |sdf| <= one voxel (the voxels next
/// to the zero crossing). Painting sets their user label and activates it; erasing deactivates and
/// zeroes it. Every edit records the voxels it changed and their previous values, so undo restores
/// exactly what was there (including a different class painted earlier).

#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace vdbpaint {

struct UserLabelEdit {
    struct Change {
        openvdb::Coord ijk;
        int32_t before, after; ///< 0 = no user label
    };
    std::vector<Change> changes; ///< sorted by coordinate
    /// Bounding box (index space) of the changed voxels; empty when nothing changed.
    openvdb::CoordBBox bounds() const;
    /// Sorts the changes by coordinate (stable: changes of one voxel keep their order).
    void sortChanges();
};

/// Which voxels (index coordinates) a brush may change, e.g. only those the viewer's camera sees;
/// empty: every voxel.
using VoxelFilter = std::function<bool(const openvdb::Coord&)>;

/// Paints @a classId on the surface voxels within @a radius metres of the polyline @a points
/// (world metres) that @a keep accepts. Creates scene.userLabel if needed. TBB-parallel over the
/// leaves the polyline's swept sphere touches (@a keep is called concurrently). @throw InputError if classId is 0 or not in scene.classes, radius <= 0,
/// or @a points is empty or not finite.
UserLabelEdit paintUserLabels(Scene& scene, int classId, double radius, const std::vector<Eigen::Vector3d>& points,
                              const VoxelFilter& keep = {});
/// The surface voxels within @a radius metres of the polyline @a points that @a keep accepts:
/// those paintUserLabels would paint there, sorted. @throw InputError as paintUserLabels for the
/// radius and points.
std::vector<openvdb::Coord> surfaceVoxelsUnder(const Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points,
                                               const VoxelFilter& keep = {});
/// Removes user labels within @a radius of the polyline (any voxel, surface or not) that @a keep
/// accepts, and prunes the leaves left empty. @throw InputError as paintUserLabels for the radius and points.
UserLabelEdit eraseUserLabels(Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points,
                              const VoxelFilter& keep = {});
/// Reverts @a edit (restores every "before"); redo() re-applies it.
void undo(Scene& scene, const UserLabelEdit& edit);
void redo(Scene& scene, const UserLabelEdit& edit);

} // namespace vdbpaint
