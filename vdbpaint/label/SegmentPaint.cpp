#include "vdbpaint/label/SegmentPaint.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vdbpaint {

namespace {

void requireSegments(const Scene& scene)
{
    if (!scene.segment) throw InputError("the scene has no segment grid (vdbpaint segment, or the viewer's segments view, makes one)");
}

/// The surface voxels of @a leaf (a segment leaf) whose segment is in @a ids (sorted) and whose
/// user label is not already @a classId, as changes to @a classId.
void leafChanges(const Scene& scene, const openvdb::Int32Tree::LeafNodeType& leaf, const std::vector<int32_t>& ids, int classId,
                 std::vector<UserLabelEdit::Change>& out)
{
    const openvdb::FloatTree::LeafNodeType* sdf = scene.sdf->tree().probeConstLeaf(leaf.origin());
    if (!sdf) return;
    const openvdb::Int32Tree::LeafNodeType* old = scene.userLabel->tree().probeConstLeaf(leaf.origin());
    const float surface = static_cast<float>(scene.voxelSize());
    for (auto it = leaf.cbeginValueOn(); it; ++it) {
        const openvdb::Index i = it.pos();
        // The segment grid may be older than the sdf (a sequence fusing on): only today's surface is painted.
        if (!std::binary_search(ids.begin(), ids.end(), *it) || !sdf->isValueOn(i) || !(std::abs(sdf->getValue(i)) <= surface)) continue;
        const int32_t before = old && old->isValueOn(i) ? old->getValue(i) : 0;
        if (before != classId) out.push_back({it.getCoord(), before, classId});
    }
}

} // namespace

std::vector<int32_t> segmentsUnderBrush(const Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points,
                                        const VoxelFilter& keep)
{
    requireSegments(scene);
    const openvdb::Int32Grid::ConstAccessor segment = scene.segment->getConstAccessor();
    std::vector<int32_t> ids;
    for (const openvdb::Coord& ijk : surfaceVoxelsUnder(scene, radius, points, keep))
        if (const int32_t id = segment.getValue(ijk); id > 0) ids.push_back(id);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
}

UserLabelEdit paintSegments(Scene& scene, int classId, const std::vector<int32_t>& segmentIds)
{
    if (classId == 0) throw InputError("class 0 (background) cannot be painted; erase removes user labels");
    if (!scene.classes.contains(classId)) throw InputError(fmt::format("class id {} is not in the class table", classId));
    requireSegments(scene);
    if (segmentIds.empty()) return {};
    std::vector<int32_t> ids = segmentIds;
    std::sort(ids.begin(), ids.end());
    if (!scene.userLabel) scene.userLabel = scene.createLabelGrid("user_label");
    std::vector<const openvdb::Int32Tree::LeafNodeType*> leaves;
    for (auto it = scene.segment->tree().cbeginLeaf(); it; ++it) leaves.push_back(&*it);
    std::vector<std::vector<UserLabelEdit::Change>> perLeaf(leaves.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) leafChanges(scene, *leaves[i], ids, classId, perLeaf[i]);
    });
    UserLabelEdit edit;
    for (const auto& changes : perLeaf) edit.changes.insert(edit.changes.end(), changes.begin(), changes.end());
    edit.sortChanges();
    redo(scene, edit); // applies every "after"
    return edit;
}

} // namespace vdbpaint
