#include "vdbpaint/render/SurfacePoints.h"

#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

namespace {

using ColourLeafT = openvdb::Vec3fTree::LeafNodeType;

/// @a colour (0-1 per channel) as 8-bit RGB.
std::array<uint8_t, 3> toRgb8(const openvdb::Vec3f& colour)
{
    std::array<uint8_t, 3> rgb;
    for (int k = 0; k < 3; ++k) rgb[k] = static_cast<uint8_t>(std::clamp(colour[k] * 255.0f + 0.5f, 0.0f, 255.0f));
    return rgb;
}

/// The observed voxels of a leaf whose stored distance lies within a band of the zero crossing,
/// as the words of a leaf mask: the voxels that may give a point.
using CandidateWords = std::array<uint64_t, LeafT::SIZE / 64>;

/// The bits of the 64 voxels from @a values on whose distance is not above @a band (NaN included,
/// as in the per-voxel test it replaces). Four voxels per SSE2 compare where there is SSE2.
uint64_t nearBits(const float* values, float band)
{
    uint64_t bits = 0;
#if defined(__SSE2__)
    const __m128 limit = _mm_set1_ps(band), absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    for (unsigned b = 0; b < 64; b += 4) {
        const __m128 magnitude = _mm_and_ps(_mm_loadu_ps(values + b), absMask);
        bits |= uint64_t(_mm_movemask_ps(_mm_cmpngt_ps(magnitude, limit))) << b;
    }
#else
    for (unsigned b = 0; b < 64; ++b) bits |= uint64_t(!(std::abs(values[b]) > band)) << b;
#endif
    return bits;
}

/// The candidate voxels of @a leaf (buffer @a values); all words 0 when it has none.
CandidateWords candidates(const LeafT& leaf, const float* values, float band, bool& any)
{
    CandidateWords words;
    uint64_t all = 0;
    for (size_t w = 0; w < words.size(); ++w) {
        const uint64_t observed = leaf.getValueMask().getWord<uint64_t>(openvdb::Index(w));
        words[w] = observed ? observed & nearBits(values + 64 * w, band) : 0;
        all |= words[w];
    }
    any = all != 0;
    return words;
}

/// Starts loading the colours of the candidate voxels @a words of a leaf with colours @a colours.
void prefetchCandidates(const CandidateWords& words, const openvdb::Vec3f* colours)
{
    for (size_t w = 0; w < words.size(); ++w)
        for (uint64_t bits = words[w]; bits; bits &= bits - 1) __builtin_prefetch(colours + 64 * w + size_t(__builtin_ctzll(bits)));
}

/// A leaf with its six face neighbours (null where there is none: a tile, read as unobserved).
struct LeafNeighbourhood {
    static constexpr openvdb::Index kStride[3] = {LeafT::DIM * LeafT::DIM, LeafT::DIM, 1};
    const LeafT& leaf;
    const float* values; ///< the leaf's buffer, fetched once: each buffer access checks for delayed loading
    const LeafT* faces[3][2];

    LeafNeighbourhood(const LeafT& l, const float* v, const openvdb::FloatGrid::ConstAccessor& sdf) : leaf(l), values(v)
    {
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                openvdb::Coord c = leaf.origin();
                c[axis] += side ? int(LeafT::DIM) : -1;
                faces[axis][side] = sdf.probeConstLeaf(c);
            }
    }

    /// Starts loading the face neighbours' values that border the leaf: they lie scattered over
    /// other leaves' buffers, and each would otherwise be a cache miss of its own.
    void prefetchFaces() const
    {
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                const LeafT* other = faces[axis][side];
                if (!other) continue;
                const float* v = other->buffer().data();
                const openvdb::Index layer = side ? 0 : (LeafT::DIM - 1) * kStride[axis];
                // The layer's 64 voxels lie in one run of 64 floats (x), eight runs of 8 (y) or
                // 64 floats 8 apart (z): one prefetch per 8 floats reaches every line they touch.
                for (openvdb::Index a = 0; a < LeafT::DIM; ++a)
                    for (openvdb::Index b = 0; b < LeafT::DIM; b += (axis == 2 ? 2 : LeafT::DIM)) {
                        const openvdb::Index i = axis == 0 ? a * kStride[1] + b : axis == 1 ? a * kStride[0] + b : a * kStride[0] + b * kStride[1];
                        __builtin_prefetch(v + layer + i);
                    }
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
        value = other->buffer().data()[m];
        return other->isValueMaskOn(m);
    }

    /// bandSdfGradient (scene/SdfGradient.h) of voxel @a n, whose value is @a centre.
    openvdb::Vec3f gradient(openvdb::Index n, float centre) const
    {
        const int local[3] = {int(n >> 6), int((n >> 3) & 7), int(n & 7)};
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
/// @a allInView (the leaf and the Newton steps out of it lie in view). Only the candidates
/// (candidates()) are visited: a leaf has about four times as many observed voxels.
void leafSurfacePoints(const LeafT& leaf, const openvdb::FloatGrid::ConstAccessor& sdf, const openvdb::Vec3fGrid::ConstAccessor* colour,
                       const ViewFrustum* view, bool allInView, const Eigen::Vector3d& gridOrigin, double voxel, float band,
                       std::vector<SurfacePoint>& out)
{
    const float* values = leaf.buffer().data();
    bool any = false;
    const CandidateWords words = candidates(leaf, values, band, any);
    if (!any) return;
    const LeafNeighbourhood around(leaf, values, sdf);
    const ColourLeafT* colourLeaf = colour ? colour->probeConstLeaf(leaf.origin()) : nullptr;
    const openvdb::Vec3f* colours = colourLeaf ? colourLeaf->buffer().data() : nullptr;
    around.prefetchFaces();
    if (colours) prefetchCandidates(words, colours);
    for (size_t w = 0; w < words.size(); ++w)
        for (uint64_t bits = words[w]; bits; bits &= bits - 1) {
            const openvdb::Index n = openvdb::Index(64 * w) + openvdb::Index(__builtin_ctzll(bits));
            const float s = values[n];
            const openvdb::Vec3f g = around.gradient(n, s);
            const float g2 = g.lengthSqr();
            if (!(g2 > 0.0f)) continue;
            const openvdb::Vec3f step = g * (s / g2);
            if (step.lengthSqr() > kMaxStepVoxels * kMaxStepVoxels) continue;
            const openvdb::Coord ijk = leaf.offsetToGlobalCoord(n);
            const Eigen::Vector3d index(ijk.x() - step.x(), ijk.y() - step.y(), ijk.z() - step.z());
            const Eigen::Vector3d world = gridOrigin + voxel * index;
            const Eigen::Vector3d normal = Eigen::Vector3d(g.x(), g.y(), g.z()) / std::sqrt(double(g2));
            if (view && (normal.dot(view->eye - world) <= 0.0 || (!allInView && !view->sees(world)))) continue;
            out.push_back({world.cast<float>(), normal.cast<float>(), ijk, colours ? toRgb8(colours[n]) : std::array<uint8_t, 3>{}});
        }
}

} // namespace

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
            std::optional<openvdb::Vec3fGrid::ConstAccessor> colour;
            if (scene.color && mWithColour) colour.emplace(scene.color->getConstAccessor());
            for (size_t c = r.begin(); c < r.end(); ++c) {
                const size_t end = std::min(leaves.leafCount(), (c + 1) * internal::kLeavesPerChunk);
                for (size_t i = c * internal::kLeavesPerChunk; i < end; ++i) {
                    const LeafT& leaf = leaves.leaf(i);
                    if (view && !view->maySee(leafCentre(leaf), leafRadius)) continue;
                    const bool allInView = view && view->seesAll(leafCentre(leaf), leafRadius + internal::kMaxStepVoxels * voxel);
                    internal::leafSurfacePoints(leaf, sdf, colour ? &*colour : nullptr, view, allInView, gridOrigin, voxel, band, mChunks[c]);
                }
            }
        },
        tbb::simple_partitioner());
    mPoints.clear();
    for (const auto& chunk : mChunks) mPoints.insert(mPoints.end(), chunk.begin(), chunk.end());
    return mPoints;
}

} // namespace vdbpaint
