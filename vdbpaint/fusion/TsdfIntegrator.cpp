#include "vdbpaint/fusion/TsdfIntegrator.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace vdbpaint {

namespace internal {

using LeafT = openvdb::FloatTree::LeafNodeType;
using ColorLeafT = openvdb::Vec3fTree::LeafNodeType;
constexpr int kLeafDim = static_cast<int>(LeafT::DIM);

/// Packs a leaf origin into one 64-bit key so origins sort and de-duplicate cheaply.
inline uint64_t packLeaf(const openvdb::Coord& c)
{
    const auto f = [](int v) { return static_cast<uint64_t>(static_cast<uint32_t>((v >> 3) + (1 << 20))) & 0x1FFFFF; };
    return (f(c.x()) << 42) | (f(c.y()) << 21) | f(c.z());
}
inline openvdb::Coord unpackLeaf(uint64_t k)
{
    const auto g = [](uint64_t v) { return (static_cast<int>(v & 0x1FFFFF) - (1 << 20)) * 8; };
    return openvdb::Coord(g(k >> 42), g(k >> 21), g(k));
}

/// The camera as the inner loops need it: world-to-camera rotation/translation in float.
struct ProjectionT {
    Eigen::Matrix3f rotation;     // world -> camera
    Eigen::Vector3f translation;  // world -> camera
    float fx, fy, cx, cy;
    int width, height;
};

/// Collects the origins of the leaves that the truncation band of @a frame passes through.
std::vector<openvdb::Coord> bandLeaves(const RgbdFrame& frame, const FusionParams& p, double voxelSize,
                                       double truncation)
{
    const cv::Mat& depth = frame.depth;
    const Intrinsics& k = frame.intrinsics;
    const Eigen::Matrix3d r = frame.cameraToWorld.linear();
    const double inv = 1.0 / voxelSize;
    const Eigen::Vector3d t = frame.cameraToWorld.translation() * inv;
    const int stride = p.pixelStride;
    const int rows = (depth.rows + stride - 1) / stride;

    tbb::enumerable_thread_specific<std::vector<uint64_t>> local;
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8), [&](const tbb::blocked_range<int>& range) {
        std::vector<uint64_t>& keys = local.local();
        // A small direct-mapped cache of recent keys: neighbouring pixels mostly hit the same few
        // leaves, so this removes nearly all duplicates before the global sort.
        constexpr size_t kCache = 512;
        uint64_t recent[kCache];
        std::fill(recent, recent + kCache, ~uint64_t(0));
        for (int row = range.begin(); row < range.end(); ++row) {
            const int v = row * stride;
            const float* d = depth.ptr<float>(v);
            for (int u = 0; u < depth.cols; u += stride) {
                const double z = d[u];
                if (!(z >= p.minDepth && z <= p.maxDepth)) continue;
                const Eigen::Vector3d ray = r * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0) * inv;
                for (const double zz : {z - truncation, z, z + truncation}) {
                    const Eigen::Vector3d w = ray * zz + t;
                    const openvdb::Coord c(static_cast<int>(std::floor(w.x() + 0.5)) & ~(kLeafDim - 1),
                                           static_cast<int>(std::floor(w.y() + 0.5)) & ~(kLeafDim - 1),
                                           static_cast<int>(std::floor(w.z() + 0.5)) & ~(kLeafDim - 1));
                    const uint64_t key = packLeaf(c);
                    uint64_t& slot = recent[(key ^ (key >> 21) ^ (key >> 42)) % kCache];
                    if (slot == key) continue;
                    slot = key;
                    keys.push_back(key);
                }
            }
        }
    });
    std::vector<uint64_t> all;
    for (auto& keys : local) all.insert(all.end(), keys.begin(), keys.end());
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    std::vector<openvdb::Coord> origins(all.size());
    std::transform(all.begin(), all.end(), origins.begin(), unpackLeaf);
    return origins;
}

/// Min and max valid depth over 8x8-pixel tiles: bounds the depth a leaf's footprint can see, so
/// voxels that cannot be within the band are rejected on their z alone, before any projection.
struct DepthTiles {
    static constexpr int kTile = 8;
    int cols = 0, rows = 0;
    std::vector<float> lo, hi; // lo > hi for a tile without valid depth

    DepthTiles(const cv::Mat& depth, float minDepth, float maxDepth)
        : cols((depth.cols + kTile - 1) / kTile), rows((depth.rows + kTile - 1) / kTile),
          lo(size_t(cols) * rows, std::numeric_limits<float>::max()), hi(size_t(cols) * rows, -std::numeric_limits<float>::max())
    {
        tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& r) {
            for (int ty = r.begin(); ty < r.end(); ++ty)
                for (int v = ty * kTile; v < std::min(depth.rows, (ty + 1) * kTile); ++v) {
                    const float* d = depth.ptr<float>(v);
                    for (int u = 0; u < depth.cols; ++u) {
                        if (!(d[u] >= minDepth && d[u] <= maxDepth)) continue;
                        const size_t t = size_t(ty) * cols + u / kTile;
                        lo[t] = std::min(lo[t], d[u]);
                        hi[t] = std::max(hi[t], d[u]);
                    }
                }
        });
    }

    /// Depth range over the pixel rectangle [u0, u1] x [v0, v1] (clamped); false if no valid depth.
    bool range(int u0, int u1, int v0, int v1, float& outLo, float& outHi) const
    {
        const int tx0 = std::max(0, u0 / kTile), tx1 = std::min(cols - 1, u1 / kTile);
        const int ty0 = std::max(0, v0 / kTile), ty1 = std::min(rows - 1, v1 / kTile);
        outLo = std::numeric_limits<float>::max();
        outHi = -std::numeric_limits<float>::max();
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx) {
                outLo = std::min(outLo, lo[size_t(ty) * cols + tx]);
                outHi = std::max(outHi, hi[size_t(ty) * cols + tx]);
            }
        return outLo <= outHi;
    }
};

struct LeafSet {
    LeafT* sdf;
    LeafT* weight;
    ColorLeafT* color;
};

/// Weight of an observation one truncation behind the surface (the ramp's floor, > 0 so that a
/// voxel's first observation always counts).
constexpr float kMinBehindWeight = 0.05f;
using Column = Eigen::Array<float, kLeafDim, 1>;
using ColumnI = Eigen::Array<int, kLeafDim, 1>;
const Column kColumnIndex = Column::LinSpaced(kLeafDim, 0.0f, float(kLeafDim - 1));

/// Updates every voxel of one leaf from the frame. Returns the number of voxels updated.
/// Templated on colour so the colour-free path carries no per-voxel branch.
template <bool kColor>
size_t integrateLeaf(const LeafSet& leaf, const ProjectionT& cam, const DepthTiles& tiles, const float* depthData,
                     const uint8_t* colorData, float minDepth, float maxDepth, float maxWeight, float voxelSize,
                     float truncation, float farthestFront)
{
    const openvdb::Coord o = leaf.sdf->origin();
    // Pixel coordinates are (A / Z, B / Z) with A = fx X + cx Z, B = fy Y + cy Z; A, B and Z are
    // linear in the voxel index, so the inner loop only adds increments and divides once.
    const Eigen::Vector3f originWorld(o.x() * voxelSize, o.y() * voxelSize, o.z() * voxelSize);
    const Eigen::Matrix3f toPixel = (Eigen::Matrix3f() << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1).finished();
    const Eigen::Vector3f base = toPixel * (cam.rotation * originWorld + cam.translation);
    const Eigen::Matrix3f step = toPixel * cam.rotation * voxelSize;
    const float dzA = step(0, 2), dzB = step(1, 2), dzZ = step(2, 2);

    float* const sdf = leaf.sdf->buffer().data();
    float* const weight = leaf.weight->buffer().data();
    openvdb::Vec3f* const rgb = kColor ? leaf.color->buffer().data() : nullptr;
    const int w = cam.width;
    const float maxU = float(cam.width) - 0.5f, maxV = float(cam.height) - 0.5f;
    // The depth range the leaf's footprint sees bounds the z of the voxels that can be updated.
    float nearZ = minDepth - truncation, farZ = std::numeric_limits<float>::max();
    {
        float u0 = std::numeric_limits<float>::max(), u1 = -u0, v0 = u0, v1 = -u0;
        bool allInFront = true;
        for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3f q = base + step * Eigen::Vector3f(float(c & 1), float((c >> 1) & 1), float(c >> 2)) * float(kLeafDim - 1);
            if (q.z() < 1e-3f) {
                allInFront = false;
                break;
            }
            u0 = std::min(u0, q.x() / q.z());
            u1 = std::max(u1, q.x() / q.z());
            v0 = std::min(v0, q.y() / q.z());
            v1 = std::max(v1, q.y() / q.z());
        }
        if (allInFront) {
            if (u1 < -0.5f || v1 < -0.5f || u0 > maxU || v0 > maxV) return 0;
            float lo, hi;
            if (!tiles.range(int(std::max(u0, 0.0f)), int(std::min(u1, maxU)) + 1, int(std::max(v0, 0.0f)),
                             int(std::min(v1, maxV)) + 1, lo, hi))
                return 0;
            farZ = hi + truncation;
            if (farthestFront < std::numeric_limits<float>::max()) nearZ = std::max(nearZ, lo - farthestFront);
        }
    }
    LeafT::NodeMaskType touched;

    // Each z column of 8 voxels runs branch-free through projection, depth gather and the band
    // test (the band test's outcome is data-dependent: branching on it mispredicts); only the
    // voxels that pass are then updated.
    size_t updated = 0;
    alignas(32) float Zs[kLeafDim], sd[kLeafDim];
    alignas(32) int pixel[kLeafDim];
    const int lastPixel = w * cam.height - 1;
    for (int x = 0; x < kLeafDim; ++x) {
        for (int y = 0; y < kLeafDim; ++y) {
            const Eigen::Vector3f q = base + step.col(0) * float(x) + step.col(1) * float(y);
            const int offset0 = (x << 6) | (y << 3);
            // Eigen packets: the projection of all 8 voxels of the column at once.
            const Column A = q.x() + dzA * kColumnIndex, B = q.y() + dzB * kColumnIndex, Z = q.z() + dzZ * kColumnIndex;
            const Column invZ = Z.max(1e-3f).inverse();
            const Column uf = A * invZ, vf = B * invZ;
            const auto in = (Z >= nearZ) && (Z <= farZ) && (uf >= -0.5f) && (vf >= -0.5f) && (uf < maxU) && (vf < maxV);
            const ColumnI p = ((vf + 0.5f).cast<int>() * w + (uf + 0.5f).cast<int>()).max(0).min(lastPixel);
            unsigned inside = 0;
            for (int z = 0; z < kLeafDim; ++z) {
                pixel[z] = p[z];
                Zs[z] = Z[z];
                inside |= unsigned(in[z]) << z;
            }
            if (!inside) continue;
            unsigned valid = 0;
            for (int z = 0; z < kLeafDim; ++z) {
                const float d = depthData[pixel[z]];
                const float dist = d - Zs[z];
                sd[z] = dist;
                valid |= unsigned(d >= minDepth && d <= maxDepth && dist >= -truncation && dist <= farthestFront) << z;
            }
            valid &= inside;
            if (!valid) continue;
            touched.getWord<uint8_t>(offset0 >> 3) |= static_cast<uint8_t>(valid);
            updated += static_cast<size_t>(__builtin_popcount(valid));
            for (unsigned m = valid; m; m &= m - 1) {
                const int z = __builtin_ctz(m);
                const int i = offset0 | z;
                // Curless & Levoy: full weight in front of the measured surface, ramping down
                // behind it, where the measurement says least about the voxel.
                const float wn = sd[z] >= 0.0f ? 1.0f : std::max(kMinBehindWeight, 1.0f + sd[z] / truncation);
                const float w0 = weight[i];
                const float inv1 = 1.0f / (w0 + wn);
                sdf[i] = (sdf[i] * w0 + wn * std::min(sd[z], truncation)) * inv1;
                weight[i] = std::min(w0 + wn, maxWeight);
                if constexpr (kColor) {
                    const uint8_t* c = colorData + 3 * pixel[z];
                    const float keep = w0 * inv1, add = wn * inv1 * (1.0f / 255.0f);
                    openvdb::Vec3f& out = rgb[i];
                    out[0] = out[0] * keep + float(c[0]) * add;
                    out[1] = out[1] * keep + float(c[1]) * add;
                    out[2] = out[2] * keep + float(c[2]) * add;
                }
            }
        }
    }
    // Activity is set once per leaf rather than bit by bit in the loop.
    leaf.sdf->setValueMask(leaf.sdf->getValueMask() | touched);
    leaf.weight->setValueMask(leaf.weight->getValueMask() | touched);
    if constexpr (kColor) leaf.color->setValueMask(leaf.color->getValueMask() | touched);
    return updated;
}

/// Orders leaves by where their centres project, in 32-pixel tiles, so that consecutive leaves
/// read neighbouring depth and colour pixels (the images do not fit in L2).
void sortByImageTile(std::vector<LeafSet>& leaves, const ProjectionT& cam, float voxelSize)
{
    std::vector<std::pair<uint32_t, LeafSet>> keyed(leaves.size());
    const float half = 0.5f * kLeafDim * voxelSize;
    for (size_t i = 0; i < leaves.size(); ++i) {
        const openvdb::Coord o = leaves[i].sdf->origin();
        const Eigen::Vector3f c = cam.rotation * Eigen::Vector3f(o.x() * voxelSize + half, o.y() * voxelSize + half,
                                                                 o.z() * voxelSize + half) + cam.translation;
        const float z = std::max(c.z(), 1e-3f);
        const int u = std::clamp(static_cast<int>((cam.fx * c.x() / z + cam.cx) / 32.0f), 0, 255);
        const int v = std::clamp(static_cast<int>((cam.fy * c.y() / z + cam.cy) / 32.0f), 0, 255);
        keyed[i] = {static_cast<uint32_t>((v << 8) | u), leaves[i]};
    }
    std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < leaves.size(); ++i) leaves[i] = keyed[i].second;
}

} // namespace internal

TsdfIntegrator::TsdfIntegrator(Scene& scene, const FusionParams& params) : mScene(scene), mParams(params)
{
    if (!(params.minDepth >= 0 && params.minDepth < params.maxDepth))
        throw InputError(fmt::format("depth range {}-{} m is empty", params.minDepth, params.maxDepth));
    if (params.pixelStride < 1) throw InputError("pixel stride must be >= 1");
    if (!(params.maxWeight >= 1)) throw InputError("max weight must be >= 1");
}

IntegrationStats TsdfIntegrator::integrate(const RgbdFrame& frame)
{
    using namespace internal;
    if (frame.depth.type() != CV_32FC1 || frame.depth.empty())
        throw FrameError(fmt::format("{}: depth must be a non-empty 32-bit float image", frame.name));
    if (!frame.color.empty() && (frame.color.size() != frame.depth.size() || frame.color.type() != CV_8UC3))
        throw FrameError(fmt::format("{}: colour is {}x{}, depth is {}x{}", frame.name, frame.color.cols,
                                     frame.color.rows, frame.depth.cols, frame.depth.rows));
    if (!frame.intrinsics.valid()) throw FrameError(fmt::format("{}: invalid intrinsics", frame.name));
    const cv::Mat depth = frame.depth.isContinuous() ? frame.depth : frame.depth.clone();
    const cv::Mat color = frame.color.empty() || frame.color.isContinuous() ? frame.color : frame.color.clone();

    const double voxel = mScene.voxelSize();
    const double trunc = mScene.truncation();
    IntegrationStats stats;

    // Pass 1: allocate the band's leaves in all three trees (serial: it changes the trees).
    const std::vector<openvdb::Coord> origins = bandLeaves(frame, mParams, voxel, trunc);
    std::vector<LeafSet> leaves(origins.size());
    {
        openvdb::FloatTree& sdfTree = mScene.sdf->tree();
        openvdb::FloatTree& weightTree = mScene.weight->tree();
        openvdb::Vec3fTree& colorTree = mScene.color->tree();
        openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree), weightAcc(weightTree);
        openvdb::tree::ValueAccessor<openvdb::Vec3fTree> colorAcc(colorTree);
        for (size_t i = 0; i < origins.size(); ++i) {
            LeafT* s = sdfAcc.probeLeaf(origins[i]);
            if (!s) {
                s = sdfAcc.touchLeaf(origins[i]);
                ++stats.newLeaves;
            }
            leaves[i].sdf = s;
            leaves[i].weight = weightAcc.touchLeaf(origins[i]);
            leaves[i].color = mParams.integrateColor ? colorAcc.touchLeaf(origins[i]) : nullptr;
        }
    }
    stats.leaves = leaves.size();

    // Pass 2: one task per group of leaves; leaves are disjoint, so no locking.
    ProjectionT cam;
    const Pose worldToCamera = frame.cameraToWorld.inverse();
    cam.rotation = worldToCamera.linear().cast<float>();
    cam.translation = worldToCamera.translation().cast<float>();
    cam.fx = static_cast<float>(frame.intrinsics.fx);
    cam.fy = static_cast<float>(frame.intrinsics.fy);
    cam.cx = static_cast<float>(frame.intrinsics.cx);
    cam.cy = static_cast<float>(frame.intrinsics.cy);
    cam.width = depth.cols;
    cam.height = depth.rows;
    sortByImageTile(leaves, cam, static_cast<float>(voxel));
    const bool useColor = mParams.integrateColor && !color.empty();
    const float* depthData = depth.ptr<float>();
    const uint8_t* colorData = useColor ? color.ptr<uint8_t>() : nullptr;
    const float minDepth = static_cast<float>(mParams.minDepth), maxDepth = static_cast<float>(mParams.maxDepth);
    const float farthestFront = mParams.carveFreeSpace ? std::numeric_limits<float>::max() : static_cast<float>(trunc);
    const DepthTiles tiles(depth, minDepth, maxDepth);
    stats.voxelsUpdated = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.size(), 16), size_t(0),
        [&](const tbb::blocked_range<size_t>& range, size_t count) {
            for (size_t i = range.begin(); i < range.end(); ++i)
                count += useColor ? integrateLeaf<true>(leaves[i], cam, tiles, depthData, colorData, minDepth, maxDepth,
                                                         mParams.maxWeight, float(voxel), float(trunc), farthestFront)
                                  : integrateLeaf<false>(leaves[i], cam, tiles, depthData, nullptr, minDepth, maxDepth,
                                                          mParams.maxWeight, float(voxel), float(trunc), farthestFront);
            return count;
        },
        std::plus<size_t>());
    return stats;
}

} // namespace vdbpaint
