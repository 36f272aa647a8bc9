#include "vdbpaint/learn/VoxelOrientedPatch.h"

#include "vdbpaint/core/Error.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgproc.hpp>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

// The loop-heavy functions are compiled twice, for AVX2 and for the baseline x86-64 (SSE2),
// and picked at load time (GCC function multi-versioning). Without FMA in either: both give the
// same floats, bit for bit.
// Not under ThreadSanitizer: the load-time resolvers would run instrumented before its runtime.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && !defined(__SANITIZE_THREAD__)
#define VDBPAINT_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define VDBPAINT_SIMD_CLONES
#endif
#if defined(__GNUC__)
#define VDBPAINT_ALWAYS_INLINE __attribute__((always_inline))
#else
#define VDBPAINT_ALWAYS_INLINE
#endif

namespace vdbpaint {

namespace internal {

using Vec3Leaf = openvdb::Vec3fTree::LeafNodeType;
constexpr int kLeafDim = int(FeatureLeaf::DIM); // as int: mixed with signed index arithmetic
constexpr int kLeafVoxels = int(FeatureLeaf::SIZE);
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kOrientationBins = 36;

/// What a missing neighbour leaf reads as.
struct MissingLeaf {
    std::array<openvdb::Vec3f, kLeafVoxels> channels;
    std::array<float, kLeafVoxels> sdf{};
    FeatureLeafMask mask; // all off
    MissingLeaf() { channels.fill(openvdb::Vec3f(kNaN)); }
};
const MissingLeaf& missingLeaf()
{
    static const MissingLeaf leaf;
    return leaf;
}

void initialPatchAxes(const Eigen::Vector3f& n, Eigen::Vector3f& x, Eigen::Vector3f& y)
{
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(n[k]) < std::abs(n[axis])) axis = k;
    x = -n[axis] * n;
    x[axis] += 1.0f;
    x.normalize();
    y = n.cross(x);
}

/// locateOnPlane with a compile-time count (N > 0) or the runtime @a count (N = 0): inlined into
/// its callers so that each clone vectorises it with its own instruction set.
template <int N>
VDBPAINT_ALWAYS_INLINE inline void locateFixed(const LeafNeighbourhood& nb, const Eigen::Vector3f& c, const Eigen::Vector3f& ax,
                                               const Eigen::Vector3f& ay, const float* u, const float* v, int count, int* cell, int* off)
{
    const int n = N > 0 ? N : count;
    const int shift = nb.shift;
    constexpr int log2 = int(FeatureLeaf::LOG2DIM);
    const float maxLocal = float(kLeafDim * nb.side) - 0.5f;
    // +0.5, then truncation of a value >= 0: the nearest voxel centre.
    const float cx = c.x() + 0.5f, cy = c.y() + 0.5f, cz = c.z() + 0.5f;
    const float ax0 = ax.x(), ax1 = ax.y(), ax2 = ax.z(), ay0 = ay.x(), ay1 = ay.y(), ay2 = ay.z();
    for (int p = 0; p < n; ++p) {
        const float fx = std::min(std::max(cx + u[p] * ax0 + v[p] * ay0, 0.0f), maxLocal);
        const float fy = std::min(std::max(cy + u[p] * ax1 + v[p] * ay1, 0.0f), maxLocal);
        const float fz = std::min(std::max(cz + u[p] * ax2 + v[p] * ay2, 0.0f), maxLocal);
        const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
        cell[p] = ((ix >> log2) << (2 * shift)) | ((iy >> log2) << shift) | (iz >> log2);
        off[p] = LeafNeighbourhood::offset(ix, iy, iz);
    }
}

VDBPAINT_SIMD_CLONES void locateOnPlane(const LeafNeighbourhood& nb, const Eigen::Vector3f& c, const Eigen::Vector3f& ax, const Eigen::Vector3f& ay,
                                        const float* u, const float* v, int count, int* cell, int* off)
{
    locateFixed<0>(nb, c, ax, ay, u, v, count, cell, off);
}

/// Leaf key of a voxel: its leaf origin.
inline openvdb::Coord leafOrigin(const openvdb::Coord& ijk) { return ijk & ~(kLeafDim - 1); }

} // namespace internal

using namespace internal;

Eigen::Vector3f rgbToLab(const Eigen::Vector3f& rgb)
{
    cv::Mat src(1, 1, CV_32FC3), dst;
    for (int c = 0; c < 3; ++c) src.at<cv::Vec3f>(0, 0)[c] = std::clamp(rgb[c], 0.0f, 1.0f);
    cv::cvtColor(src, dst, cv::COLOR_RGB2Lab);
    const cv::Vec3f lab = dst.at<cv::Vec3f>(0, 0);
    return {lab[0], lab[1], lab[2]};
}

Eigen::Vector3f vopChannels(const Eigen::Vector3f& lab, const LabRatioGuard& guard)
{
    const float s = lab[1] + lab[2];
    const float d = std::abs(s) >= guard.labEpsilon ? s : (s >= 0.0f ? guard.labEpsilon : -guard.labEpsilon);
    const float k = guard.ratioClamp;
    return {lab[0], std::clamp(lab[1] / d, -k, k), std::clamp(lab[2] / d, -k, k)};
}

VopParams paperVopParams()
{
    VopParams params;
    params.patchSize = 13;
    params.pixelSize = 0.01;
    params.geometricContext = false;
    return params;
}

std::string vopLayout(const VopParams& params)
{
    return fmt::format("vop patch={} pixel={} context={}", params.patchSize, params.pixelSize,
                       params.geometricContext ? fmt::format("{}", fmt::join(params.contextBlocks, ",")) : "0");
}

VopParams vopParamsFromLayout(const std::string& layout)
{
    if (layout.empty()) return paperVopParams();
    VopParams params;
    std::istringstream in(layout);
    std::string kind, patch, pixel, context, extra;
    in >> kind >> patch >> pixel >> context;
    const auto value = [&](const std::string& field, const char* key) {
        if (field.rfind(key, 0) != 0) throw InputError(fmt::format("unknown feature layout '{}' (this build knows vop layouts)", layout));
        return field.substr(std::strlen(key));
    };
    if (kind != "vop" || (in >> extra)) throw InputError(fmt::format("unknown feature layout '{}' (this build knows vop layouts)", layout));
    try {
        params.patchSize = std::stoi(value(patch, "patch="));
        params.pixelSize = std::stod(value(pixel, "pixel="));
        const std::string blocks = value(context, "context=");
        params.geometricContext = blocks != "0";
        params.contextBlocks.clear();
        std::istringstream list(blocks);
        for (std::string item; params.geometricContext && std::getline(list, item, ',');) params.contextBlocks.push_back(std::stoi(item));
    } catch (const std::logic_error&) {
        throw InputError(fmt::format("unreadable feature layout '{}'", layout));
    }
    return params;
}

// ---------------------------------------------------------------------------------------------
// VoxelFeatures

VoxelFeatures::VoxelFeatures(const Scene& scene, const SceneFrame& frame, double reachMetres, ChannelKind kind,
                             const LabRatioGuard& guard)
    : mScene(scene), mFrame(frame), mKind(kind), mGuard(guard)
{
    const openvdb::math::Transform& xform = *scene.transform();
    if (!xform.isLinear() || !xform.hasUniformScale())
        throw InputError("voxel features need a linear scene transform with a uniform scale");
    if (!frame.up.allFinite() || std::abs(frame.up.norm() - 1.0f) > 1e-3f || !std::isfinite(frame.floorHeight))
        throw InputError("voxel features: the scene frame's up must be a unit vector and its floor height finite");
    if (!(guard.labEpsilon > 0.0f) || !(guard.ratioClamp > 0.0f))
        throw InputError("voxel features: the Lab ratio guard's epsilon and clamp must be positive");
    const double voxel = scene.voxelSize();
    mReachVoxels = std::max(1, static_cast<int>(std::ceil(reachMetres / voxel + 0.5)));
    mReachLeaves = (mReachVoxels + kLeafDim - 1) / kLeafDim;
    if (mReachLeaves > 3) throw InputError(fmt::format("voxel features reach {} m: more than 24 voxels", reachMetres));

    // Height = up . (J ijk + t) - floor; the angle is taken in index space with up mapped by J^T
    // (exact for the similarity transforms Scene uses).
    const openvdb::Vec3d w0 = xform.indexToWorld(openvdb::Vec3d(0.0));
    const Eigen::Matrix3d jac = indexToWorldJacobian(xform);
    for (int k = 0; k < 3; ++k)
        mHeightSlope[k] = static_cast<float>(frame.up.x() * jac(0, k) + frame.up.y() * jac(1, k) + frame.up.z() * jac(2, k));
    mUpIndex = mHeightSlope.normalized();
    mHeightOffset = static_cast<float>(frame.up.x() * w0.x() + frame.up.y() * w0.y() + frame.up.z() * w0.z() - frame.floorHeight);
    refresh();
}

VoxelFeatures::~VoxelFeatures() = default;

void VoxelFeatures::refresh()
{
    const Scene& scene = mScene;
    mChannels.reset(new openvdb::Vec3fTree(scene.sdf->tree(), openvdb::Vec3f(kNaN), openvdb::TopologyCopy()));
    openvdb::tree::LeafManager<openvdb::Vec3fTree> leaves(*mChannels);
    const openvdb::FloatTree& sdfTree = scene.sdf->tree();
    const openvdb::FloatTree& weightTree = scene.weight->tree();
    const openvdb::Vec3fTree& colorTree = scene.color->tree();
    const ChannelKind kind = mKind;
    const LabRatioGuard guard = mGuard;
    leaves.foreach([&](Vec3Leaf& leaf, size_t) {
        const openvdb::Coord origin = leaf.origin();
        const FeatureLeaf* sdf = sdfTree.probeConstLeaf(origin);
        const FeatureLeaf* weight = weightTree.probeConstLeaf(origin);
        const Vec3Leaf* color = colorTree.probeConstLeaf(origin);
        openvdb::Vec3f* out = leaf.buffer().data();
        if (!sdf) { // an active tile: not expected from fusion or import; read as unobserved
            std::fill(out, out + kLeafVoxels, openvdb::Vec3f(kNaN));
            return;
        }
        const float weightTile = weight ? 0.0f : weightTree.getValue(origin);
        const openvdb::Vec3f colorTile = color ? openvdb::Vec3f(0.0f) : colorTree.getValue(origin);
        std::array<bool, kLeafVoxels> valid;
        for (int n = 0; n < kLeafVoxels; ++n) valid[n] = sdf->isValueOn(n) && (weight ? weight->getValue(n) : weightTile) > 0.0f;
        if (kind == ChannelKind::Sdf) {
            for (int n = 0; n < kLeafVoxels; ++n) out[n] = valid[n] ? openvdb::Vec3f(sdf->getValue(n), 0.0f, 0.0f) : openvdb::Vec3f(kNaN);
            return;
        }
        std::array<cv::Vec3f, kLeafVoxels> rgb;
        for (int n = 0; n < kLeafVoxels; ++n) {
            const openvdb::Vec3f c = color ? color->getValue(n) : colorTile;
            if (!std::isfinite(c.x()) || !std::isfinite(c.y()) || !std::isfinite(c.z())) valid[n] = false;
            for (int k = 0; k < 3; ++k) rgb[n][k] = valid[n] ? std::clamp(c[k], 0.0f, 1.0f) : 0.0f;
        }
        if (kind == ChannelKind::Rgb) {
            for (int n = 0; n < kLeafVoxels; ++n) out[n] = valid[n] ? openvdb::Vec3f(rgb[n][0], rgb[n][1], rgb[n][2]) : openvdb::Vec3f(kNaN);
            return;
        }
        // One cvtColor per leaf: a 1 x 512 float image (a single row runs on this thread).
        std::array<cv::Vec3f, kLeafVoxels> lab;
        const cv::Mat src(1, kLeafVoxels, CV_32FC3, rgb.data());
        cv::Mat dst(1, kLeafVoxels, CV_32FC3, lab.data());
        cv::cvtColor(src, dst, cv::COLOR_RGB2Lab);
        for (int n = 0; n < kLeafVoxels; ++n) {
            if (!valid[n]) {
                out[n] = openvdb::Vec3f(kNaN);
                continue;
            }
            const Eigen::Vector3f v = vopChannels(Eigen::Vector3f(lab[n][0], lab[n][1], lab[n][2]), guard);
            out[n] = openvdb::Vec3f(v.x(), v.y(), v.z());
        }
    });
}

void VoxelFeatures::fillNeighbourhood(const openvdb::Coord& origin, LeafNeighbourhood& nb) const
{
    const MissingLeaf& missing = missingLeaf();
    const int side = 2 * mReachLeaves + 1;
    int shift = 0;
    while ((1 << shift) < side) ++shift;
    const size_t size = size_t(1) << (3 * shift);
    nb.origin = origin;
    nb.reachLeaves = mReachLeaves;
    nb.side = side;
    nb.shift = shift;
    nb.tableOrigin = origin - openvdb::Coord(kLeafDim * mReachLeaves);
    nb.channels.assign(size, missing.channels.data());
    nb.sdf.assign(size, missing.sdf.data());
    nb.sdfMask.assign(size, &missing.mask);
    const openvdb::FloatTree& sdfTree = mScene.sdf->tree();
    for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j)
            for (int k = 0; k < side; ++k) {
                const openvdb::Coord o = nb.tableOrigin + openvdb::Coord(i * kLeafDim, j * kLeafDim, k * kLeafDim);
                const size_t idx = (size_t(i) << (2 * shift)) | (size_t(j) << shift) | size_t(k);
                if (const Vec3Leaf* c = mChannels->probeConstLeaf(o)) nb.channels[idx] = c->buffer().data();
                if (const FeatureLeaf* s = sdfTree.probeConstLeaf(o)) {
                    nb.sdf[idx] = s->buffer().data();
                    nb.sdfMask[idx] = &s->getValueMask();
                }
            }
}

bool VoxelFeatures::normalAt(const LeafNeighbourhood& nb, int offset, Eigen::Vector3f& n) const
{
    // bandSdfGradient (scene/SdfGradient.h) on the leaf table: no tree lookups per voxel.
    const openvdb::Coord centre = nb.centreVoxel(offset);
    const int c[3] = {centre.x(), centre.y(), centre.z()};
    const float s0 = nb.sdf[nb.index(c[0], c[1], c[2])][offset];
    Eigen::Vector3f g;
    for (int a = 0; a < 3; ++a) {
        int lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
        --lo[a];
        ++hi[a];
        const int li = nb.index(lo[0], lo[1], lo[2]), lo_off = LeafNeighbourhood::offset(lo[0], lo[1], lo[2]);
        const int hiIdx = nb.index(hi[0], hi[1], hi[2]), hiOff = LeafNeighbourhood::offset(hi[0], hi[1], hi[2]);
        const bool onLo = nb.sdfMask[li]->isOn(lo_off), onHi = nb.sdfMask[hiIdx]->isOn(hiOff);
        const float sLo = nb.sdf[li][lo_off], sHi = nb.sdf[hiIdx][hiOff];
        g[a] = onLo && onHi ? 0.5f * (sHi - sLo) : onHi ? sHi - s0 : onLo ? s0 - sLo : 0.0f;
    }
    const float len = g.norm();
    if (!(len > 1e-6f * static_cast<float>(mScene.voxelSize()))) return false;
    n = g / len;
    return true;
}

bool VoxelFeatures::geometry(const LeafNeighbourhood& nb, int offset, Eigen::Vector3f& n, float* tail) const
{
    const openvdb::Coord ijk = nb.origin + FeatureLeaf::offsetToLocalCoord(openvdb::Index(offset));
    const bool hasNormal = normalAt(nb, offset, n);
    tail[0] = hasNormal ? std::acos(std::clamp(n.dot(mUpIndex), -1.0f, 1.0f)) : kNaN;
    tail[1] = mHeightSlope.x() * float(ijk.x()) + mHeightSlope.y() * float(ijk.y()) + mHeightSlope.z() * float(ijk.z()) + mHeightOffset;
    return hasNormal;
}

void VoxelFeatures::compute(const std::vector<openvdb::Coord>& voxels, float* out) const
{
    const size_t count = voxels.size();
    if (count == 0) return;
    // Order: the input itself when it already comes in runs of one leaf, else sorted by leaf.
    std::vector<uint32_t> order(count);
    for (size_t i = 0; i < count; ++i) order[i] = static_cast<uint32_t>(i);
    size_t runs = 1;
    for (size_t i = 1; i < count; ++i)
        if (leafOrigin(voxels[i]) != leafOrigin(voxels[i - 1])) ++runs;
    if (runs * 16 > count) {
        struct Item {
            openvdb::Coord origin;
            uint32_t index;
        };
        std::vector<Item> items(count);
        for (size_t i = 0; i < count; ++i) items[i] = {leafOrigin(voxels[i]), static_cast<uint32_t>(i)};
        tbb::parallel_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
            return a.origin < b.origin || (a.origin == b.origin && a.index < b.index);
        });
        for (size_t i = 0; i < count; ++i) order[i] = items[i].index;
    }
    std::vector<size_t> starts;
    for (size_t i = 0; i < count; ++i)
        if (i == 0 || leafOrigin(voxels[order[i]]) != leafOrigin(voxels[order[i - 1]])) starts.push_back(i);
    starts.push_back(count);

    const size_t dim = static_cast<size_t>(dimension());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, starts.size() - 1), [&](const tbb::blocked_range<size_t>& range) {
        LeafNeighbourhood nb;
        std::vector<int> offsets;
        std::vector<float*> rows;
        for (size_t g = range.begin(); g < range.end(); ++g) {
            const size_t begin = starts[g], end = starts[g + 1];
            fillNeighbourhood(leafOrigin(voxels[order[begin]]), nb);
            offsets.clear();
            rows.clear();
            for (size_t i = begin; i < end; ++i) {
                const openvdb::Coord& v = voxels[order[i]];
                offsets.push_back(LeafNeighbourhood::offset(v.x(), v.y(), v.z()));
                rows.push_back(out + size_t(order[i]) * dim);
            }
            leafFeatures(nb, offsets.data(), offsets.size(), rows.data());
        }
    });
}

void VoxelFeatures::computeLeaf(const openvdb::Coord& origin, std::vector<int>& offsets, std::vector<float>& out) const
{
    offsets.clear();
    const openvdb::Coord o = leafOrigin(origin);
    const FeatureLeaf* sdf = mScene.sdf->tree().probeConstLeaf(o);
    if (!sdf) {
        out.clear();
        return;
    }
    const float trunc = static_cast<float>(mScene.truncation());
    const float* values = sdf->buffer().data();
    for (auto it = sdf->getValueMask().beginOn(); it; ++it)
        if (std::abs(values[it.pos()]) < trunc) offsets.push_back(static_cast<int>(it.pos()));
    const size_t dim = static_cast<size_t>(dimension());
    out.resize(offsets.size() * dim); // no clear() first: every value is written, zero-filling is waste
    if (offsets.empty()) return;
    std::vector<float*> rows(offsets.size());
    for (size_t i = 0; i < offsets.size(); ++i) rows[i] = out.data() + i * dim;
    LeafNeighbourhood nb;
    fillNeighbourhood(o, nb);
    leafFeatures(nb, offsets.data(), offsets.size(), rows.data());
}

// ---------------------------------------------------------------------------------------------
// VoxelOrientedPatch

namespace {
/// Metres between the orientation samples.
double orientationPixel(const VopParams& p, double voxel)
{
    return p.orientationPixelSize > 0.0 ? p.orientationPixelSize : std::max(p.pixelSize, voxel);
}
/// Orientation samples from the centre to the edge of their grid.
int orientationHalf(const VopParams& p, double voxel)
{
    return std::max(1, static_cast<int>(std::lround(0.5 * (p.patchSize - 1) * p.pixelSize / orientationPixel(p, voxel))));
}
/// The farthest sample from the centre, metres: a corner of the patch or of the orientation grid.
double vopReach(const VopParams& p, double voxel)
{
    return std::max(0.5 * (p.patchSize - 1) * p.pixelSize, orientationHalf(p, voxel) * orientationPixel(p, voxel)) * std::sqrt(2.0);
}
const VopParams& checked(const VopParams& p)
{
    if (p.patchSize < 3 || p.patchSize > 31 || p.patchSize % 2 == 0)
        throw InputError(fmt::format("VOP patch size {} must be odd, 3..31", p.patchSize));
    if (!(p.pixelSize > 0.0) || !std::isfinite(p.pixelSize)) throw InputError(fmt::format("VOP pixel size {} m must be positive", p.pixelSize));
    if (!(p.orientationSigma > 0.0)) throw InputError("VOP orientation sigma must be positive");
    if (!(p.orientationPixelSize >= 0.0) || !std::isfinite(p.orientationPixelSize))
        throw InputError("VOP orientation pixel size must be >= 0 (0: automatic)");
    return p;
}
} // namespace


VoxelOrientedPatch::VoxelOrientedPatch(const Scene& scene, const SceneFrame& frame, VopParams params)
    : VoxelFeatures(scene, frame, vopReach(checked(params), scene.voxelSize()), ChannelKind::VopLab, params.guard), mParams(params)
{
    if (params.geometricContext) {
        GeometricContextParams context;
        context.blockLeaves = params.contextBlocks;
        mContext = std::make_unique<GeometricContext>(scene, frame, context);
    }
    const int r = params.patchSize, pixels = r * r;
    const float h = 0.5f * float(r - 1);
    const float step = static_cast<float>(params.pixelSize / scene.voxelSize());
    mU.resize(pixels);
    mV.resize(pixels);
    for (int row = 0; row < r; ++row)
        for (int col = 0; col < r; ++col) {
            mU[row * r + col] = (float(col) - h) * step;
            mV[row * r + col] = (float(row) - h) * step;
        }

    // The orientation grid: the same extent, pixels no finer than a voxel.
    const double orientPixel = orientationPixel(params, scene.voxelSize());
    const int half = orientationHalf(params, scene.voxelSize());
    const int ro = 2 * half + 1;
    const float ostep = static_cast<float>(orientPixel / scene.voxelSize());
    const double sigma = params.orientationSigma * params.pixelSize / orientPixel; // orientation pixels
    const float inv2s2 = static_cast<float>(1.0 / (2.0 * sigma * sigma));
    OrientationGrid& g = mOrientation;
    g.side = ro;
    g.padWidth = ro + 4;
    const int padded = g.padWidth * g.padWidth;
    g.u.resize(size_t(ro) * ro);
    g.v.resize(size_t(ro) * ro);
    g.padIndex.resize(size_t(ro) * ro);
    g.weight.assign(padded, 0.0f);
    g.invWeight.assign(padded, 0.0f);
    const float taps[5] = {1.0f, 4.0f, 6.0f, 4.0f, 1.0f};
    for (int row = 0; row < ro; ++row)
        for (int col = 0; col < ro; ++col) {
            const int p = row * ro + col, i = (row + 2) * g.padWidth + col + 2;
            const float du = float(col - half), dv = float(row - half);
            g.u[p] = du * ostep;
            g.v[p] = dv * ostep;
            g.padIndex[p] = i;
            const bool interior = row > 0 && row < ro - 1 && col > 0 && col < ro - 1;
            g.weight[i] = interior ? std::exp(-(du * du + dv * dv) * inv2s2) : 0.0f;
            if (interior) g.interior.push_back(i);
            // The binomial weights that fall inside the grid (all pixels valid).
            float wx = 0.0f, wy = 0.0f;
            for (int d = -2; d <= 2; ++d) {
                if (col + d >= 0 && col + d < ro) wx += taps[d + 2];
                if (row + d >= 0 && row + d < ro) wy += taps[d + 2];
            }
            g.invWeight[i] = 1.0f / (wx * wy);
        }
}

namespace {

/// Per-task scratch of the VOP kernel: cells of the output patch, the orientation grid padded by
/// 2 zero pixels each side.
struct VopScratch {
    std::vector<int> cell, off;
    std::vector<float> binf, lum, valid, h, hw, sm, sw, mag;
    VopScratch(int pixels, int padded)
        : cell(pixels), off(pixels), binf(padded, 0.0f), lum(padded, 0.0f), valid(padded, 0.0f), h(padded, 0.0f), hw(padded, 0.0f),
          sm(padded, 0.0f), sw(padded, 0.0f), mag(padded, 0.0f)
    {
    }
};

} // namespace

VDBPAINT_SIMD_CLONES float VoxelOrientedPatch::orientation(const LeafNeighbourhood& nb, const Eigen::Vector3f& centre, const Eigen::Vector3f& x0,
                                                           const Eigen::Vector3f& y0, void* scratch) const
{
    // Compile-time sizes for the usual grids (2 cm and 1 cm voxels): constant trip counts.
    switch (mOrientation.side) {
    case 7: return orientationOf<7>(nb, centre, x0, y0, scratch);
    case 13: return orientationOf<13>(nb, centre, x0, y0, scratch);
    default: return orientationOf<0>(nb, centre, x0, y0, scratch);
    }
}

template <int Side>
VDBPAINT_ALWAYS_INLINE inline float VoxelOrientedPatch::orientationOf(const LeafNeighbourhood& nb, const Eigen::Vector3f& centre,
                                                                      const Eigen::Vector3f& x0, const Eigen::Vector3f& y0, void* scratch) const
{
    const OrientationGrid& g = mOrientation;
    VopScratch& s = *static_cast<VopScratch*>(scratch);
    const int ro = Side > 0 ? Side : g.side, pixels = ro * ro, W = ro + 4, padded = W * W;
    const openvdb::Vec3f* const* table = nb.channels.data();
    int* const cell = s.cell.data();
    int* const off = s.off.data();
    float* const lum = s.lum.data();
    float* const sm = s.sm.data();
    float* const mag = s.mag.data();
    float* const binf = s.binf.data();
    const float* weight = g.weight.data();
    const int* padIndex = g.padIndex.data();
    // Gradients at grid rows 1 .. ro-2 (padded rows 3 .. ro), from the first interior pixel to the
    // last; the weight is 0 off the interior.
    const int gBegin = 3 * W + 3, gEnd = ro * W + ro + 1;

    locateFixed<Side * Side>(nb, centre, x0, y0, g.u.data(), g.v.data(), pixels, cell, off);
    int invalid = 0;
    for (int p = 0; p < pixels; ++p) {
        const float v = table[cell[p]][off[p]][0];
        lum[padIndex[p]] = v;
        invalid += v != v;
    }

    // Smoothing (binomial 1 4 6 4 1 along rows, then columns; see the header), normalised by the
    // weights of the valid pixels: precomputed when all are valid.
    // (Loops written out, not a helper: a helper would not be compiled for the AVX2 clone.)
    float* const h = s.h.data();
    for (int i = 2; i < padded - 2; ++i) h[i] = lum[i - 2] + 4.0f * lum[i - 1] + 6.0f * lum[i] + 4.0f * lum[i + 1] + lum[i + 2];
    for (int i = 2 * W; i < padded - 2 * W; ++i) sm[i] = h[i - 2 * W] + 4.0f * h[i - W] + 6.0f * h[i] + 4.0f * h[i + W] + h[i + 2 * W];
    if (invalid == 0) {
        const float* invWeight = g.invWeight.data();
        for (int i = gBegin - W - 1; i < gEnd + W + 1; ++i) sm[i] *= invWeight[i];
    } else {
        // NaN pixels count as 0 with weight 0 and stay NaN (selects of constants: they vectorise).
        float* const valid = s.valid.data();
        for (int p = 0; p < pixels; ++p) {
            const int i = padIndex[p];
            const bool ok = lum[i] == lum[i];
            valid[i] = ok ? 1.0f : 0.0f;
            lum[i] = ok ? lum[i] : 0.0f;
        }
        float* const hw = s.hw.data();
        float* const sw = s.sw.data();
        for (int i = 2; i < padded - 2; ++i) {
            h[i] = lum[i - 2] + 4.0f * lum[i - 1] + 6.0f * lum[i] + 4.0f * lum[i + 1] + lum[i + 2];
            hw[i] = valid[i - 2] + 4.0f * valid[i - 1] + 6.0f * valid[i] + 4.0f * valid[i + 1] + valid[i + 2];
        }
        for (int i = 2 * W; i < padded - 2 * W; ++i) {
            sm[i] = h[i - 2 * W] + 4.0f * h[i - W] + 6.0f * h[i] + 4.0f * h[i + W] + h[i + 2 * W];
            sw[i] = hw[i - 2 * W] + 4.0f * hw[i - W] + 6.0f * hw[i] + 4.0f * hw[i + W] + hw[i + 2 * W];
        }
        for (int i = gBegin - W - 1; i < gEnd + W + 1; ++i)
            sm[i] = sm[i] / std::max(sw[i], 1.0f) + (std::isgreater(valid[i], 0.0f) ? 0.0f : kNaN);
    }

    // Histogram (36 bins, bin k centred on k * 10 degrees) of the gradients of the smoothed L,
    // weighted by magnitude and the Gaussian. atan2 and the magnitude come from polynomials
    // (magnitude error < 1e-4 relative), the selects are arithmetic and the bin stays a float
    // here, so that the loop vectorises (with trapping math on, GCC neither if-converts ordinary
    // ?: on floats nor vectorises float-to-int conversions).
    constexpr float pi = openvdb::math::pi<float>();
    const float toBin = float(kOrientationBins) / (2.0f * pi);
    for (int i = gBegin; i < gEnd; ++i) {
        const float gx = sm[i + 1] - sm[i - 1], gy = sm[i + W] - sm[i - W];
        const float ax = std::abs(gx), ay = std::abs(gy);
        const float mx = std::max(ax, ay), mn = std::min(ax, ay);
        const float a = mn / (mx + 1e-30f), q = a * a;
        const float t0 = ((-0.0464964749f * q + 0.15931422f) * q - 0.327622764f) * q * a + a; // atan(a), a in [0, 1]
        const float s1 = std::isgreater(ay, ax) ? 1.0f : 0.0f;
        const float t1 = t0 + s1 * (0.5f * pi - 2.0f * t0);
        const float s2 = std::isless(gx, 0.0f) ? 1.0f : 0.0f;
        const float t2 = t1 + s2 * (pi - 2.0f * t1);
        const float t3 = std::copysign(t2, gy);
        const float m = mx * (((0.024161113f * q - 0.106784040f) * q + 0.496816735f) * q + 1.000092023f);
        // Below 0.01 L units the gradient is the smoothing's rounding noise; max(0, NaN) = 0 drops
        // gradients with an invalid neighbour.
        const float keep = std::isgreaterequal(m, 0.01f) ? 1.0f : 0.0f;
        mag[i] = std::max(0.0f, m * weight[i] * keep);
        binf[i] = t3 * toBin + (float(kOrientationBins) + 0.5f); // 18.5 .. 54.5, or NaN
    }
    // Two interleaved histograms over the interior pixels: neighbours often share a bin, and one
    // histogram would chain every add through memory.
    std::array<std::array<float, kOrientationBins>, 2> twin{};
    const int* interior = g.interior.data();
    const int interiorCount = static_cast<int>(g.interior.size());
    for (int k = 0; k < interiorCount; ++k) {
        const int i = interior[k];
        const float b = binf[i]; // NaN only with an invalid neighbour, where mag is 0
        const int wide = b == b ? static_cast<int>(b) : 0;
        twin[k & 1][wide >= kOrientationBins ? wide - kOrientationBins : wide] += mag[i];
    }
    std::array<float, kOrientationBins> hist;
    for (int b = 0; b < kOrientationBins; ++b) hist[b] = twin[0][b] + twin[1][b];
    int peak = 0;
    for (int b = 1; b < kOrientationBins; ++b)
        if (hist[b] > hist[peak]) peak = b;
    if (!(hist[peak] > 0.0f)) return 0.0f;
    float shiftBins = 0.0f;
    if (mParams.refineOrientation) {
        const float l = hist[(peak + kOrientationBins - 1) % kOrientationBins], c = hist[peak], r = hist[(peak + 1) % kOrientationBins];
        const float denom = l - 2.0f * c + r;
        if (denom < 0.0f) shiftBins = std::clamp(0.5f * (l - r) / denom, -0.5f, 0.5f);
    }
    return (float(peak) + shiftBins) * (2.0f * pi / float(kOrientationBins));
}

void VoxelOrientedPatch::leafFeatures(const LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const
{
    const int r = mParams.patchSize, pixels = r * r;
    const int vopSize = pixels * 3;
    VopScratch s(std::max(pixels, mOrientation.side * mOrientation.side), mOrientation.padWidth * mOrientation.padWidth);
    int* const cell = s.cell.data();
    int* const off = s.off.data();
    const float* shape = mContext ? mContext->leafShape(nb.origin) : nullptr;
    const int shapes = mContext ? mContext->dimension() - GeometricContext::kRoomValues : 0;
    for (size_t j = 0; j < count; ++j) {
        const int n = offsets[j];
        float* row = rows[j];
        if (mContext) {
            float* context = row + vopSize + 2;
            if (shape) std::copy(shape, shape + shapes, context);
            else std::fill(context, context + shapes, kNaN);
            mContext->roomValues(nb.origin + FeatureLeaf::offsetToLocalCoord(openvdb::Index(n)), context + shapes);
        }
        Eigen::Vector3f normal;
        if (!geometry(nb, n, normal, row + vopSize)) {
            std::fill(row, row + vopSize, kNaN);
            continue;
        }
        const Eigen::Vector3f centre = localCentre(nb, n);
        Eigen::Vector3f x0, y0;
        initialPatchAxes(normal, x0, y0);
        const float theta = orientation(nb, centre, x0, y0, &s);
        // The rotated patch, all channels.
        const float ct = std::cos(theta), st = std::sin(theta);
        samplePatch(nb, centre, ct * x0 + st * y0, ct * y0 - st * x0, row, cell, off);
    }
}

VDBPAINT_SIMD_CLONES void VoxelOrientedPatch::samplePatch(const LeafNeighbourhood& nb, const Eigen::Vector3f& centre, const Eigen::Vector3f& x,
                                                          const Eigen::Vector3f& y, float* row, int* cell, int* off) const
{
    const int pixels = mParams.patchSize * mParams.patchSize;
    const openvdb::Vec3f* const* table = nb.channels.data();
    if (pixels == 49) locateFixed<49>(nb, centre, x, y, mU.data(), mV.data(), pixels, cell, off);
    else if (pixels == 169) locateFixed<169>(nb, centre, x, y, mU.data(), mV.data(), pixels, cell, off);
    else locateFixed<0>(nb, centre, x, y, mU.data(), mV.data(), pixels, cell, off);
    for (int p = 0; p < pixels; ++p) {
        const openvdb::Vec3f& c = table[cell[p]][off[p]];
        row[3 * p] = c[0];
        row[3 * p + 1] = c[1];
        row[3 * p + 2] = c[2];
    }
}

} // namespace vdbpaint
