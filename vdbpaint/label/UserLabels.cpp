#include "vdbpaint/label/UserLabels.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <openvdb/tools/Prune.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vdbpaint {

namespace {

using openvdb::Coord;
using openvdb::Vec3d;

constexpr int kLeafDim = static_cast<int>(openvdb::Int32Tree::LeafNodeType::DIM);
/// Distance from a leaf's centre to its farthest voxel centre, in voxels.
const double kLeafReach = 0.5 * (kLeafDim - 1) * std::sqrt(3.0);

/// The stroke in index space, where voxel centres are the integer coordinates.
class Brush {
public:
    Brush(const Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points)
    {
        if (!(radius > 0) || !std::isfinite(radius)) throw InputError(fmt::format("brush radius must be positive, got {}", radius));
        if (points.empty()) throw InputError("a stroke needs at least one point");
        for (const Eigen::Vector3d& p : points) {
            if (!p.allFinite()) throw InputError("stroke points must be finite");
            mPoints.push_back(scene.transform()->worldToIndex(Vec3d(p.x(), p.y(), p.z())));
        }
        mRadius = radius / scene.voxelSize();
    }

    /// Segments (a, b) of the polyline; a single point is the segment (p, p), i.e. a sphere.
    size_t segmentCount() const { return std::max<size_t>(1, mPoints.size() - 1); }
    const Vec3d& start(size_t s) const { return mPoints[s]; }
    const Vec3d& end(size_t s) const { return mPoints[std::min(s + 1, mPoints.size() - 1)]; }
    double radius() const { return mRadius; }

    static double distanceSq(const Vec3d& p, const Vec3d& a, const Vec3d& b)
    {
        const Vec3d ab = b - a;
        const double len2 = ab.lengthSqr();
        const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        return (a + ab * t - p).lengthSqr();
    }

    /// Whether segment @a s may cover a voxel of the leaf at @a origin.
    bool reaches(size_t s, const Coord& origin) const
    {
        const Vec3d centre = origin.asVec3d() + Vec3d(0.5 * (kLeafDim - 1));
        const double reach = mRadius + kLeafReach;
        return distanceSq(centre, start(s), end(s)) <= reach * reach;
    }

    /// The segments that may cover a voxel of the leaf at @a origin (empty: the leaf is untouched).
    std::vector<size_t> segmentsNear(const Coord& origin) const
    {
        std::vector<size_t> near;
        for (size_t s = 0; s < segmentCount(); ++s)
            if (reaches(s, origin)) near.push_back(s);
        return near;
    }

    bool covers(const Coord& ijk, const std::vector<size_t>& segments) const
    {
        const Vec3d p = ijk.asVec3d();
        for (const size_t s : segments)
            if (distanceSq(p, start(s), end(s)) <= mRadius * mRadius) return true;
        return false;
    }

private:
    std::vector<Vec3d> mPoints;
    double mRadius = 0;
};

/// The leaves of @a tree the brush's swept sphere touches, sorted by origin. Probes the leaf
/// origins around each segment, unless that would probe more than the tree has leaves.
template <typename TreeT>
std::vector<const typename TreeT::LeafNodeType*> leavesUnder(const TreeT& tree, const Brush& brush)
{
    using LeafT = typename TreeT::LeafNodeType;
    // Index-space bounds of each segment's swept sphere.
    std::vector<std::pair<Vec3d, Vec3d>> boxes;
    double probes = 0;
    bool inRange = true; // far outside the int range coordinates cannot be probed; a scan still works
    for (size_t s = 0; s < brush.segmentCount(); ++s) {
        const Vec3d lo = openvdb::math::minComponent(brush.start(s), brush.end(s)) - Vec3d(brush.radius());
        const Vec3d hi = openvdb::math::maxComponent(brush.start(s), brush.end(s)) + Vec3d(brush.radius());
        double count = 1;
        for (int a = 0; a < 3; ++a) {
            count *= std::floor(hi[a] / kLeafDim) - std::floor(lo[a] / kLeafDim) + 1;
            inRange = inRange && lo[a] > -1e9 && hi[a] < 1e9;
        }
        probes += count;
        boxes.emplace_back(lo, hi);
    }
    std::vector<const LeafT*> leaves;
    if (inRange && probes <= double(tree.leafCount())) {
        for (size_t s = 0; s < boxes.size(); ++s) {
            const Coord a = Coord::floor(boxes[s].first) & ~(kLeafDim - 1), b = Coord::floor(boxes[s].second) & ~(kLeafDim - 1);
            for (int x = a.x(); x <= b.x(); x += kLeafDim)
                for (int y = a.y(); y <= b.y(); y += kLeafDim)
                    for (int z = a.z(); z <= b.z(); z += kLeafDim)
                        if (const Coord origin(x, y, z); brush.reaches(s, origin))
                            if (const LeafT* leaf = tree.probeConstLeaf(origin)) leaves.push_back(leaf);
        }
    }
    else
        for (auto it = tree.cbeginLeaf(); it; ++it)
            if (!brush.segmentsNear(it->origin()).empty()) leaves.push_back(&*it);
    std::sort(leaves.begin(), leaves.end(), [](const LeafT* a, const LeafT* b) { return a->origin() < b->origin(); });
    leaves.erase(std::unique(leaves.begin(), leaves.end()), leaves.end());
    return leaves;
}

/// Runs @a visit(leaf, segments, changes) on each leaf in parallel and joins the changes in
/// coordinate order.
template <typename LeafT, typename Visit>
UserLabelEdit collect(const std::vector<const LeafT*>& leaves, const Brush& brush, const Visit& visit)
{
    std::vector<std::vector<UserLabelEdit::Change>> perLeaf(leaves.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) visit(*leaves[i], brush.segmentsNear(leaves[i]->origin()), perLeaf[i]);
    });
    UserLabelEdit edit;
    for (auto& changes : perLeaf) edit.changes.insert(edit.changes.end(), changes.begin(), changes.end());
    edit.sortChanges();
    return edit;
}

/// Sets each voxel to its "after" (or "before") label; 0 deactivates it.
void apply(Scene& scene, const UserLabelEdit& edit, bool forward)
{
    if (edit.changes.empty()) return;
    if (!scene.userLabel) scene.userLabel = scene.createLabelGrid("user_label");
    openvdb::Int32Grid::Accessor acc = scene.userLabel->getAccessor();
    bool removed = false;
    for (const UserLabelEdit::Change& c : edit.changes) {
        const int32_t value = forward ? c.after : c.before;
        if (value != 0) acc.setValueOn(c.ijk, value);
        else {
            acc.setValueOff(c.ijk, 0);
            removed = true;
        }
    }
    // Leaves left without labels would otherwise stay in the tree and in saved files.
    if (removed) openvdb::tools::pruneInactive(scene.userLabel->tree());
}

} // namespace

void UserLabelEdit::sortChanges()
{
    std::stable_sort(changes.begin(), changes.end(), [](const Change& a, const Change& b) { return a.ijk < b.ijk; });
}

openvdb::CoordBBox UserLabelEdit::bounds() const
{
    openvdb::CoordBBox box;
    for (const Change& c : changes) box.expand(c.ijk);
    return box;
}

UserLabelEdit paintUserLabels(Scene& scene, int classId, double radius, const std::vector<Eigen::Vector3d>& points,
                              const VoxelFilter& keep)
{
    if (classId == 0) throw InputError("class 0 (background) cannot be painted; erase removes user labels");
    if (!scene.classes.contains(classId)) throw InputError(fmt::format("class id {} is not in the class table", classId));
    const Brush brush(scene, radius, points);
    if (!scene.userLabel) scene.userLabel = scene.createLabelGrid("user_label");
    const float surface = static_cast<float>(scene.voxelSize());
    const openvdb::Int32Tree& labels = scene.userLabel->tree();
    using SdfLeaf = openvdb::FloatTree::LeafNodeType;
    UserLabelEdit edit = collect(leavesUnder(scene.sdf->tree(), brush), brush,
                                 [&](const SdfLeaf& leaf, const std::vector<size_t>& segments, std::vector<UserLabelEdit::Change>& out) {
        const openvdb::Int32Tree::LeafNodeType* old = labels.probeConstLeaf(leaf.origin());
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            if (!(std::abs(*it) <= surface) || !brush.covers(it.getCoord(), segments) || (keep && !keep(it.getCoord()))) continue;
            const openvdb::Index i = it.pos();
            const int32_t before = old && old->isValueOn(i) ? old->getValue(i) : 0;
            if (before != classId) out.push_back({it.getCoord(), before, classId});
        }
    });
    apply(scene, edit, true);
    return edit;
}

std::vector<Coord> surfaceVoxelsUnder(const Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points,
                                      const VoxelFilter& keep)
{
    const Brush brush(scene, radius, points);
    const float surface = static_cast<float>(scene.voxelSize());
    using SdfLeaf = openvdb::FloatTree::LeafNodeType;
    // The voxels are gathered as the (unchanged) changes of an edit: collect() keeps them in order.
    const UserLabelEdit found = collect(leavesUnder(scene.sdf->tree(), brush), brush,
                                        [&](const SdfLeaf& leaf, const std::vector<size_t>& segments, std::vector<UserLabelEdit::Change>& out) {
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (std::abs(*it) <= surface && brush.covers(it.getCoord(), segments) && (!keep || keep(it.getCoord())))
                out.push_back({it.getCoord(), 0, 0});
    });
    std::vector<Coord> voxels;
    voxels.reserve(found.changes.size());
    for (const UserLabelEdit::Change& c : found.changes) voxels.push_back(c.ijk);
    return voxels;
}

UserLabelEdit eraseUserLabels(Scene& scene, double radius, const std::vector<Eigen::Vector3d>& points, const VoxelFilter& keep)
{
    const Brush brush(scene, radius, points);
    if (!scene.userLabel) return {};
    using LabelLeaf = openvdb::Int32Tree::LeafNodeType;
    UserLabelEdit edit = collect(leavesUnder(scene.userLabel->tree(), brush), brush,
                                 [&](const LabelLeaf& leaf, const std::vector<size_t>& segments, std::vector<UserLabelEdit::Change>& out) {
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (*it != 0 && brush.covers(it.getCoord(), segments) && (!keep || keep(it.getCoord()))) out.push_back({it.getCoord(), *it, 0});
    });
    apply(scene, edit, true);
    return edit;
}

void undo(Scene& scene, const UserLabelEdit& edit) { apply(scene, edit, false); }
void redo(Scene& scene, const UserLabelEdit& edit) { apply(scene, edit, true); }

} // namespace vdbpaint
