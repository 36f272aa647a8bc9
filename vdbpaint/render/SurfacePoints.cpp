#include "vdbpaint/render/SurfacePoints.h"

#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vdbpaint {

namespace internal {

/// Newton steps longer than this (voxels) come from a distance that does not fit its gradient
/// (the edge of the observed band): such voxels give no point.
constexpr float kMaxStepVoxels = 1.5f;
/// Leaves one task scans (the unit of the thread-count-independent order).
constexpr size_t kLeavesPerChunk = 32;

/// A camera in the grid's world frame, with the tests on leaves and points.
struct ViewFrustum {
    Eigen::Matrix3d worldToCamera;
    Eigen::Vector3d eye;
    Intrinsics k;
    DepthRange range;

    Eigen::Vector3d toCamera(const Eigen::Vector3d& world) const { return worldToCamera * (world - eye); }

    /// Whether [@a lo, @a hi] / [@a zNear, @a zFar] may fall within [0, size) once scaled by @a f and moved by @a c.
    static bool overlaps(double lo, double hi, double zNear, double zFar, double f, double c, int size)
    {
        const double a = f * (lo >= 0 ? lo / zFar : lo / zNear) + c;
        const double b = f * (hi >= 0 ? hi / zNear : hi / zFar) + c;
        return b >= -0.5 && a <= size - 0.5;
    }

    /// Whether [@a lo, @a hi] / [@a zNear, @a zFar], scaled by @a f and moved by @a c, lies within [0, size).
    static bool within(double lo, double hi, double zNear, double zFar, double f, double c, int size)
    {
        const double a = f * (lo >= 0 ? lo / zFar : lo / zNear) + c;
        const double b = f * (hi >= 0 ? hi / zNear : hi / zFar) + c;
        return a >= -0.5 && b < size - 0.5;
    }

    /// Whether any part of the sphere at @a centre (world) of @a radius may be seen.
    bool maySee(const Eigen::Vector3d& centre, double radius) const
    {
        const Eigen::Vector3d c = toCamera(centre);
        if (c.z() + radius < range.min || c.z() - radius > range.max) return false;
        const double zNear = std::max(c.z() - radius, range.min), zFar = c.z() + radius;
        return overlaps(c.x() - radius, c.x() + radius, zNear, zFar, k.fx, k.cx, k.width) &&
               overlaps(c.y() - radius, c.y() + radius, zNear, zFar, k.fy, k.cy, k.height);
    }

    /// Whether every point of the sphere at @a centre (world) of @a radius is in view (sees()).
    bool seesAll(const Eigen::Vector3d& centre, double radius) const
    {
        const Eigen::Vector3d c = toCamera(centre);
        const double zNear = c.z() - radius, zFar = c.z() + radius;
        return zNear >= range.min && zFar <= range.max && within(c.x() - radius, c.x() + radius, zNear, zFar, k.fx, k.cx, k.width) &&
               within(c.y() - radius, c.y() + radius, zNear, zFar, k.fy, k.cy, k.height);
    }

    bool sees(const Eigen::Vector3d& world) const
    {
        const Eigen::Vector3d c = toCamera(world);
        if (c.z() < range.min || c.z() > range.max) return false;
        const double u = k.fx * c.x() / c.z() + k.cx, v = k.fy * c.y() / c.z() + k.cy;
        return u >= -0.5 && v >= -0.5 && u < k.width - 0.5 && v < k.height - 0.5;
    }
};

using LeafT = openvdb::FloatTree::LeafNodeType;
using ColourLeafT = openvdb::Vec3fTree::LeafNodeType;

/// @a colour (0-1 per channel) as 8-bit RGB.
std::array<uint8_t, 3> toRgb8(const openvdb::Vec3f& colour)
{
    std::array<uint8_t, 3> rgb;
    for (int k = 0; k < 3; ++k) rgb[k] = static_cast<uint8_t>(std::clamp(colour[k] * 255.0f + 0.5f, 0.0f, 255.0f));
    return rgb;
}

/// A leaf with its six face neighbours (null where there is none: a tile, read as unobserved).
struct LeafNeighbourhood {
    static constexpr openvdb::Index kStride[3] = {LeafT::DIM * LeafT::DIM, LeafT::DIM, 1};
    const LeafT& leaf;
    const float* values; ///< the leaf's buffer, fetched once: each buffer access checks for delayed loading
    const LeafT* faces[3][2];

    LeafNeighbourhood(const LeafT& l, const openvdb::FloatGrid::ConstAccessor& sdf) : leaf(l), values(l.buffer().data())
    {
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                openvdb::Coord c = leaf.origin();
                c[axis] += side ? int(LeafT::DIM) : -1;
                faces[axis][side] = sdf.probeConstLeaf(c);
            }
    }

    /// The value of the neighbour of voxel @a n one step along @a axis (@a sign +1 or -1), and
    /// whether it is observed.
    bool neighbour(openvdb::Index n, int local, int axis, int sign, float& value) const
    {
        const openvdb::Index stride = kStride[axis], wrap = (LeafT::DIM - 1) * stride;
        if (local + sign >= 0 && local + sign < int(LeafT::DIM)) {
            const openvdb::Index m = sign > 0 ? n + stride : n - stride;
            value = values[m];
            return leaf.isValueMaskOn(m);
        }
        const LeafT* other = faces[axis][sign > 0];
        if (!other) return false;
        const openvdb::Index m = sign > 0 ? n - wrap : n + wrap;
        value = other->getValue(m);
        return other->isValueMaskOn(m);
    }

    /// bandSdfGradient (scene/SdfGradient.h) of voxel @a n, whose value is @a centre.
    openvdb::Vec3f gradient(openvdb::Index n, float centre) const
    {
        const openvdb::Coord local = LeafT::offsetToLocalCoord(n);
        openvdb::Vec3f g;
        for (int axis = 0; axis < 3; ++axis) {
            float lo = 0.0f, hi = 0.0f;
            const bool onLo = neighbour(n, local[axis], axis, -1, lo), onHi = neighbour(n, local[axis], axis, +1, hi);
            g[axis] = onLo && onHi ? 0.5f * (hi - lo) : onHi ? hi - centre : onLo ? centre - lo : 0.0f;
        }
        return g;
    }
};

/// The surface points of one leaf (see the file's comment); @a view tests each point unless
/// @a allInView (the leaf and the Newton steps out of it lie in view).
void leafSurfacePoints(const LeafT& leaf, const openvdb::FloatGrid::ConstAccessor& sdf, const ColourLeafT* colour,
                       const ViewFrustum* view, bool allInView, const Eigen::Vector3d& gridOrigin, double voxel, float band,
                       std::vector<SurfacePoint>& out)
{
    const LeafNeighbourhood around(leaf, sdf);
    for (auto it = leaf.getValueMask().beginOn(); it; ++it) {
        const openvdb::Index n = it.pos();
        const float s = around.values[n];
        if (std::abs(s) > band) continue;
        const openvdb::Coord ijk = leaf.offsetToGlobalCoord(n);
        const openvdb::Vec3f g = around.gradient(n, s);
        const float g2 = g.lengthSqr();
        if (!(g2 > 0.0f)) continue;
        const openvdb::Vec3f step = g * (s / g2);
        if (step.lengthSqr() > kMaxStepVoxels * kMaxStepVoxels) continue;
        const Eigen::Vector3d index(ijk.x() - step.x(), ijk.y() - step.y(), ijk.z() - step.z());
        const Eigen::Vector3d world = gridOrigin + voxel * index;
        const Eigen::Vector3d normal = Eigen::Vector3d(g.x(), g.y(), g.z()) / std::sqrt(double(g2));
        if (view && (normal.dot(view->eye - world) <= 0.0 || (!allInView && !view->sees(world)))) continue;
        out.push_back({world.cast<float>(), normal.cast<float>(), ijk, colour ? toRgb8(colour->getValue(n)) : std::array<uint8_t, 3>{}});
    }
}

} // namespace internal

const std::vector<SurfacePoint>& VisibleSurface::extract(const Scene& scene, const Intrinsics& camera,
                                                         const Pose& cameraToWorld, const DepthRange& range)
{
    const internal::ViewFrustum view{cameraToWorld.linear().transpose(), cameraToWorld.translation(), camera, range};
    return collect(scene, &view);
}

const std::vector<SurfacePoint>& VisibleSurface::extractAll(const Scene& scene) { return collect(scene, nullptr); }

const std::vector<SurfacePoint>& VisibleSurface::collect(const Scene& scene, const internal::ViewFrustum* view)
{
    const double voxel = scene.voxelSize();
    const float band = float(mBandVoxels * voxel);
    const openvdb::Vec3d o = scene.indexOrigin();
    const Eigen::Vector3d gridOrigin(o.x(), o.y(), o.z());
    using internal::LeafT;
    const double leafRadius = std::sqrt(3.0) * 0.5 * LeafT::DIM * voxel;
    const auto leafCentre = [&](const LeafT& leaf) {
        const openvdb::Vec3d c = leaf.origin().asVec3d() + 0.5 * (LeafT::DIM - 1);
        return Eigen::Vector3d(gridOrigin + voxel * Eigen::Vector3d(c.x(), c.y(), c.z()));
    };

    const openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    // Fixed chunks of leaves (simple_partitioner splits down to the grain and no further), each
    // filling its own list; the lists are joined in chunk order.
    const size_t chunks = (leaves.leafCount() + internal::kLeavesPerChunk - 1) / internal::kLeavesPerChunk;
    mChunks.resize(chunks);
    for (auto& chunk : mChunks) chunk.clear();
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<size_t>& r) {
            const openvdb::FloatGrid::ConstAccessor sdf = scene.sdf->getConstAccessor();
            for (size_t c = r.begin(); c < r.end(); ++c) {
                const size_t end = std::min(leaves.leafCount(), (c + 1) * internal::kLeavesPerChunk);
                for (size_t i = c * internal::kLeavesPerChunk; i < end; ++i) {
                    const LeafT& leaf = leaves.leaf(i);
                    if (view && !view->maySee(leafCentre(leaf), leafRadius)) continue;
                    const bool allInView = view && view->seesAll(leafCentre(leaf), leafRadius + internal::kMaxStepVoxels * voxel);
                    const internal::ColourLeafT* colourLeaf = scene.color ? scene.color->constTree().probeConstLeaf(leaf.origin()) : nullptr;
                    internal::leafSurfacePoints(leaf, sdf, colourLeaf, view, allInView, gridOrigin, voxel, band, mChunks[c]);
                }
            }
        },
        tbb::simple_partitioner());
    mPoints.clear();
    for (const auto& chunk : mChunks) mPoints.insert(mPoints.end(), chunk.begin(), chunk.end());
    return mPoints;
}

} // namespace vdbpaint
