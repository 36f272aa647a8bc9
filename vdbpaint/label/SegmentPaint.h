#pragma once
/// @file SegmentPaint.h
/// @brief The snap brush: a dab paints the whole surface segments it touches (scene.segment,
/// segment/SurfaceSegmentation.h) instead of only the voxels under it, as an undoable user-label
/// edit (UserLabels.h).
///
/// @code
/// const std::vector<int32_t> ids = segmentsUnderBrush(scene, radius, {hit}, view.visibleVoxels(scene));
/// const UserLabelEdit edit = paintSegments(scene, classId, ids); // undo(scene, edit) restores
/// @endcode

#include "vdbpaint/label/UserLabels.h"

#include <cstdint>
#include <vector>

namespace vdbpaint {

/// The segment ids (sorted, unique, >= 1) of the surface voxels within @a radius metres of the
/// polyline @a points that @a keep accepts (surfaceVoxelsUnder); voxels without a segment add none.
/// @throw InputError when the scene has no segment grid, and as paintUserLabels for the radius and
/// points.
std::vector<int32_t> segmentsUnderBrush(const Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points,
                                        const VoxelFilter& keep = {});

/// Paints @a classId on every surface voxel (|sdf| <= one voxel) whose segment is in
/// @a segmentIds, seen or not: the segments are painted whole. Creates scene.userLabel if needed.
/// TBB-parallel over the segment grid's leaves. An empty list changes nothing.
/// @throw InputError if classId is 0 or not in scene.classes, or the scene has no segment grid.
UserLabelEdit paintSegments(Scene& scene, int classId, const std::vector<int32_t>& segmentIds);

} // namespace vdbpaint
