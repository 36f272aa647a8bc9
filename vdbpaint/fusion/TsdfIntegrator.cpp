#include "vdbpaint/fusion/TsdfIntegrator.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <bitset>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace vdbpaint {

namespace internal {

using LeafT = openvdb::FloatTree::LeafNodeType;
using ColorLeafT = openvdb::Vec3fTree::LeafNodeType;
constexpr int kLeafDim = static_cast<int>(LeafT::DIM);

constexpr int kBrickDim = kLeafDim / 2; ///< a leaf is 2x2x2 bricks of 4^3 voxels

/// floor() as an int: without SSE4.1's roundss, std::floor compiles to a long emulation, and the
/// band sampling calls it three times a sample. @a v must be within int range.
inline int floorToInt(float v)
{
    const int i = static_cast<int>(v); // toward zero
    return i - (static_cast<float>(i) > v);
}

/// A leaf the band passes through, and which of its 8 bricks (bit = 4 bx + 2 by + bz) it touches.
struct BandLeaf {
    openvdb::Coord origin;
    uint8_t bricks;
};

/// The camera as the inner loops need it: world-to-camera rotation/translation in float.
struct Projection {
    Eigen::Matrix3f rotation;     // world -> camera
    Eigen::Vector3f translation;  // world -> camera
    float fx, fy, cx, cy;
    int width, height;
};

/// Collects the leaves (and bricks of leaves) that the truncation band of @a frame passes through.
std::vector<BandLeaf> bandLeaves(const RgbdFrame& frame, const FusionParams& p, double voxelSize,
                                       double truncation)
{
    const cv::Mat& depth = frame.depth;
    const Intrinsics& k = frame.intrinsics;
    const Eigen::Matrix3f r = frame.cameraToWorld.linear().cast<float>();
    const float inv = static_cast<float>(1.0 / voxelSize);
    // Index space shifted by half a voxel, so that truncation toward -infinity (floor) of a
    // position gives the nearest voxel.
    const Eigen::Vector3f t = (frame.cameraToWorld.translation() / voxelSize).cast<float>() + Eigen::Vector3f::Constant(0.5f);
    // Samples must be closer than a brick (4 voxels), across and along the rays, or a brick the
    // band passes through may be missed: blocks of pixelStride^2 pixels are sampled once when
    // their footprint is small enough, more densely when it is not (far away, low resolution).
    const int block = p.pixelStride;
    const double reach = 0.75 * kBrickDim * voxelSize * k.fx; // pixels x metres
    const int alongRay = static_cast<int>(std::ceil(2.0 * truncation / (0.5 * kBrickDim * voxelSize))) + 1;
    const float trunc = static_cast<float>(truncation), spacing = 2.0f * trunc / float(alongRay - 1);
    const float minDepth = static_cast<float>(p.minDepth), maxDepth = static_cast<float>(p.maxDepth);
    const auto measured = [&](float z) { return z >= minDepth && z <= maxDepth; };
    const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy), cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
    const int blockRows = (depth.rows + block - 1) / block;

    // The band's bricks as the active voxels of a mask tree at brick resolution (one voxel per
    // 4^3 voxels), one tree per thread: consecutive samples mostly fall in the accessor's cached
    // leaf, so a sample is a bit set.
    tbb::enumerable_thread_specific<openvdb::MaskTree> local;
    tbb::parallel_for(tbb::blocked_range<int>(0, blockRows, 4), [&](const tbb::blocked_range<int>& range) {
        openvdb::tree::ValueAccessor<openvdb::MaskTree> mask(local.local());
        // Marks the bricks along the ray through pixel (u, v) from z - truncation to z + truncation.
        const auto sample = [&](float u, float v, float z) {
            // Points along the ray, in index space: start + s * step (incremental, in float: exact
            // enough for index coordinates far below 2^24).
            const Eigen::Vector3f ray = r * Eigen::Vector3f((u - cx) / fx, (v - cy) / fy, 1.0f) * inv;
            Eigen::Vector3f w = ray * (z - trunc) + t;
            const Eigen::Vector3f step = ray * spacing;
            for (int s = 0; s < alongRay; ++s, w += step)
                mask.setValueOn(openvdb::Coord(floorToInt(w.x()) >> 2, floorToInt(w.y()) >> 2, floorToInt(w.z()) >> 2));
        };
        for (int by = range.begin(); by < range.end(); ++by) {
            const int v0 = by * block, v1 = std::min(depth.rows, v0 + block);
            for (int u0 = 0; u0 < depth.cols; u0 += block) {
                const int u1 = std::min(depth.cols, u0 + block);
                // The block's farthest valid depth sets the spacing (the footprint grows with depth).
                float zFar = 0.0f, zNear = maxDepth;
                for (int v = v0; v < v1; ++v) {
                    const float* row = depth.ptr<float>(v);
                    for (int u = u0; u < u1; ++u) {
                        const bool valid = measured(row[u]);
                        zFar = std::max(zFar, valid ? row[u] : 0.0f);
                        zNear = std::min(zNear, valid ? row[u] : maxDepth);
                    }
                }
                if (zFar == 0.0f) continue; // nothing valid in the block
                const int step = std::clamp(static_cast<int>(reach / zFar), 1, block);
                if (step == block) {
                    // One ray through the block's centre; a second where its depths span more than
                    // the band (an occluding edge), so both surfaces are covered.
                    const float uc = 0.5f * float(u0 + u1 - 1), vc = 0.5f * float(v0 + v1 - 1);
                    if (zFar - zNear > trunc) {
                        sample(uc, vc, zFar);
                        sample(uc, vc, zNear);
                    } else {
                        sample(uc, vc, 0.5f * (zNear + zFar));
                    }
                } else {
                    for (int v = v0; v < v1; v += step)
                        for (int u = u0; u < u1; u += step) {
                            const float z = depth.ptr<float>(v)[u];
                            if (measured(z)) sample(float(u), float(v), z);
                        }
                }
            }
        }
    });
    // Leaves come in the mask tree's order: consecutive leaves are neighbours in space, which
    // integrates faster than leaves sorted by the image tile they project to.
    auto mask = local.begin();
    if (mask == local.end()) return {};
    for (auto other = std::next(mask); other != local.end(); ++other) mask->topologyUnion(*other);
    // A mask leaf (8^3 bricks) holds 4^3 whole grid leaves of 2^3 bricks each.
    std::vector<BandLeaf> leaves;
    for (auto leaf = mask->cbeginLeaf(); leaf; ++leaf) {
        std::array<uint8_t, 64> bricks{};
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            const openvdb::Coord b = it.getCoord() - leaf->origin();
            bricks[size_t(((b.x() >> 1) << 4) | ((b.y() >> 1) << 2) | (b.z() >> 1))] |=
                static_cast<uint8_t>(1u << ((b.x() & 1) << 2 | (b.y() & 1) << 1 | (b.z() & 1)));
        }
        for (int i = 0; i < 64; ++i)
            if (bricks[size_t(i)])
                leaves.push_back({openvdb::Coord((leaf->origin().x() + (i >> 4) * 2) * kBrickDim,
                                                 (leaf->origin().y() + ((i >> 2) & 3) * 2) * kBrickDim,
                                                 (leaf->origin().z() + (i & 3) * 2) * kBrickDim), bricks[size_t(i)]});
    }
    return leaves;
}

struct LeafSet {
    uint8_t bricks;
    LeafT* sdf;
    LeafT* weight;
    ColorLeafT* color;
};

/// Weight of an observation one truncation behind the surface (the ramp's floor, > 0 so that a
/// voxel's first observation always counts).
constexpr float kMinBehindWeight = 0.05f;
// A brick column of 4 voxels in one register (GCC/Clang vector extensions: SSE on x86-64, NEON on
// ARM). Eigen's 4-arrays compiled their comparisons and int casts to scalar branches here.
static_assert(kBrickDim == 4, "a column is one 4-lane register");
using Column = float __attribute__((vector_size(16)));
using ColumnMask = int32_t __attribute__((vector_size(16))); ///< lanes -1 (true) or 0
using ColumnIndex = int32_t __attribute__((vector_size(16)));
constexpr Column kColumnIndex = {0.0f, 1.0f, 2.0f, 3.0f};
inline Column columnMin(Column a, Column b) { return a < b ? a : b; }
inline Column columnMax(Column a, Column b) { return a > b ? a : b; }
inline Column loadColumn(const float* p)
{
    Column c;
    std::memcpy(&c, p, sizeof c);
    return c;
}
inline void storeColumn(float* p, Column c) { std::memcpy(p, &c, sizeof c); }
inline unsigned laneBits(ColumnMask m) { return unsigned(m[0] & 1) | unsigned(m[1] & 2) | unsigned(m[2] & 4) | unsigned(m[3] & 8); }

/// Updates the voxels of a leaf's touched bricks from the frame. Returns how many were updated.
/// Templated on colour so the colour-free path carries no per-voxel branch.
template <bool kColor>
__attribute__((always_inline)) inline size_t integrateLeaf(const LeafSet& leaf, const Projection& cam, const float* depthData,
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
    // Voxels nearer than this cannot reach valid depth; it also keeps 1/Z away from Z <= 0.
    const float nearZ = minDepth - truncation;
    const float invTruncation = 1.0f / truncation;
    LeafT::NodeMaskType touched;

    // Each brick column of 4 voxels runs branch-free through projection, depth gather, band test
    // and update (which voxels pass is data-dependent: branching on it mispredicts).
    const float lastU = float(cam.width - 1), lastV = float(cam.height - 1);
    for (int brick = 0; brick < 8; ++brick) {
      if (!(leaf.bricks & (1u << brick))) continue;
      const int bx = (brick >> 2) * kBrickDim, by = ((brick >> 1) & 1) * kBrickDim, bz = (brick & 1) * kBrickDim;
      for (int x = bx; x < bx + kBrickDim; ++x) {
        for (int y = by; y < by + kBrickDim; ++y) {
            const Eigen::Vector3f q = base + step.col(0) * float(x) + step.col(1) * float(y) + step.col(2) * float(bz);
            const int offset0 = (x << 6) | (y << 3) | bz;
            const Column A = q.x() + dzA * kColumnIndex, B = q.y() + dzB * kColumnIndex, Z = q.z() + dzZ * kColumnIndex;
            const Column invZ = 1.0f / columnMax(Z, Column{} + 1e-3f);
            const Column uf = A * invZ, vf = B * invZ;
            const ColumnMask inside = (Z >= nearZ) & (uf >= -0.5f) & (vf >= -0.5f) & (uf < maxU) & (vf < maxV);
            if (!laneBits(inside)) continue;
            // Clamped before the conversion, so lanes outside the image stay in int range.
            const ColumnIndex pu = __builtin_convertvector(columnMin(columnMax(uf + 0.5f, Column{}), Column{} + lastU), ColumnIndex);
            const ColumnIndex pv = __builtin_convertvector(columnMin(columnMax(vf + 0.5f, Column{}), Column{} + lastV), ColumnIndex);
            const ColumnIndex pixel = pv * w + pu;
            const Column d = {depthData[pixel[0]], depthData[pixel[1]], depthData[pixel[2]], depthData[pixel[3]]};
            const Column sd = d - Z;
            const ColumnMask on = inside & (d >= minDepth) & (d <= maxDepth) & (sd >= -truncation) & (sd <= farthestFront);
            const unsigned valid = laneBits(on);
            if (!valid) continue;
            touched.getWord<uint8_t>(offset0 >> 3) |= static_cast<uint8_t>(valid << bz);
            // A lane that fails keeps its values exactly: keep 1, add 0.
            // Curless & Levoy: full weight in front of the measured surface, ramping down behind
            // it, where the measurement says least about the voxel.
            const Column ramp = columnMin(Column{} + 1.0f, columnMax(Column{} + kMinBehindWeight, 1.0f + sd * invTruncation));
            const Column wn = on ? ramp : Column{};
            const Column w0 = loadColumn(weight + offset0);
            const Column total = w0 + wn;
            const Column inv1 = 1.0f / columnMax(total, Column{} + 1e-6f);
            const Column keep = on ? w0 * inv1 : Column{} + 1.0f, add = wn * inv1;
            const Column target = on ? columnMin(sd, Column{} + truncation) : Column{}; // sd may be NaN off the band
            storeColumn(sdf + offset0, loadColumn(sdf + offset0) * keep + add * target);
            storeColumn(weight + offset0, columnMin(total, Column{} + maxWeight));
            if constexpr (kColor) {
                // 4 RGB voxels are 12 floats: three registers, with keep and add spread to match.
                float* out = &rgb[offset0][0];
                const Column addColor = add * (1.0f / 255.0f);
                const uint8_t* c0 = colorData + 3 * pixel[0];
                const uint8_t* c1 = colorData + 3 * pixel[1];
                const uint8_t* c2 = colorData + 3 * pixel[2];
                const uint8_t* c3 = colorData + 3 * pixel[3];
                const Column in0 = {float(c0[0]), float(c0[1]), float(c0[2]), float(c1[0])};
                const Column in1 = {float(c1[1]), float(c1[2]), float(c2[0]), float(c2[1])};
                const Column in2 = {float(c2[2]), float(c3[0]), float(c3[1]), float(c3[2])};
                constexpr ColumnIndex s0 = {0, 0, 0, 1}, s1 = {1, 1, 2, 2}, s2 = {2, 3, 3, 3};
                storeColumn(out, loadColumn(out) * __builtin_shuffle(keep, s0) + in0 * __builtin_shuffle(addColor, s0));
                storeColumn(out + 4, loadColumn(out + 4) * __builtin_shuffle(keep, s1) + in1 * __builtin_shuffle(addColor, s1));
                storeColumn(out + 8, loadColumn(out + 8) * __builtin_shuffle(keep, s2) + in2 * __builtin_shuffle(addColor, s2));
            }
        }
      }
    }
    // Activity is set once per leaf rather than bit by bit in the loop.
    leaf.sdf->setValueMask(leaf.sdf->getValueMask() | touched);
    leaf.weight->setValueMask(leaf.weight->getValueMask() | touched);
    if constexpr (kColor) leaf.color->setValueMask(leaf.color->getValueMask() | touched);
    return touched.countOn(); // a voxel is updated at most once a frame
}

// The update loop is built twice where GCC targets x86-64: for AVX2 + FMA (x86-64-v3) and for the
// baseline; the loader picks what the CPU runs.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VDBPAINT_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define VDBPAINT_CPU_CLONES
#endif

/// One leaf, with colour unless @a colorData is null.
VDBPAINT_CPU_CLONES size_t integrateLeafOnThisCpu(const LeafSet& leaf, const Projection& cam, const float* depthData,
                                                  const uint8_t* colorData, float minDepth, float maxDepth,
                                                  float maxWeight, float voxelSize, float truncation, float farthestFront)
{
    return colorData ? integrateLeaf<true>(leaf, cam, depthData, colorData, minDepth, maxDepth, maxWeight, voxelSize,
                                           truncation, farthestFront)
                     : integrateLeaf<false>(leaf, cam, depthData, nullptr, minDepth, maxDepth, maxWeight, voxelSize,
                                            truncation, farthestFront);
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

    // Pass 1: find the band's leaves in all three trees (in parallel: after the first frames
    // nearly all exist), then allocate the missing ones (serial: it changes the trees).
    const std::vector<BandLeaf> band = bandLeaves(frame, mParams, voxel, trunc);
    std::vector<LeafSet> leaves(band.size());
    {
        openvdb::FloatTree& sdfTree = mScene.sdf->tree();
        openvdb::FloatTree& weightTree = mScene.weight->tree();
        openvdb::Vec3fTree& colorTree = mScene.color->tree();
        const bool withColor = mParams.integrateColor;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, band.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
            openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree), weightAcc(weightTree);
            openvdb::tree::ValueAccessor<openvdb::Vec3fTree> colorAcc(colorTree);
            for (size_t i = range.begin(); i < range.end(); ++i) {
                const openvdb::Coord& origin = band[i].origin;
                leaves[i] = {band[i].bricks, sdfAcc.probeLeaf(origin), weightAcc.probeLeaf(origin),
                             withColor ? colorAcc.probeLeaf(origin) : nullptr};
            }
        });
        openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree), weightAcc(weightTree);
        openvdb::tree::ValueAccessor<openvdb::Vec3fTree> colorAcc(colorTree);
        for (LeafSet& leaf : leaves) {
            if (leaf.sdf && leaf.weight && (leaf.color || !withColor)) continue;
            const openvdb::Coord origin = band[size_t(&leaf - leaves.data())].origin;
            if (!leaf.sdf) {
                leaf.sdf = sdfAcc.touchLeaf(origin);
                ++stats.newLeaves;
            }
            if (!leaf.weight) leaf.weight = weightAcc.touchLeaf(origin);
            if (!leaf.color && withColor) leaf.color = colorAcc.touchLeaf(origin);
        }
    }
    stats.leaves = leaves.size();
    for (const LeafSet& l : leaves) stats.bricks += std::bitset<8>(l.bricks).count();

    // Pass 2: one task per group of leaves; leaves are disjoint, so no locking.
    Projection cam;
    const Pose worldToCamera = frame.cameraToWorld.inverse();
    cam.rotation = worldToCamera.linear().cast<float>();
    cam.translation = worldToCamera.translation().cast<float>();
    cam.fx = static_cast<float>(frame.intrinsics.fx);
    cam.fy = static_cast<float>(frame.intrinsics.fy);
    cam.cx = static_cast<float>(frame.intrinsics.cx);
    cam.cy = static_cast<float>(frame.intrinsics.cy);
    cam.width = depth.cols;
    cam.height = depth.rows;
    const float* depthData = depth.ptr<float>();
    const uint8_t* colorData = mParams.integrateColor && !color.empty() ? color.ptr<uint8_t>() : nullptr;
    const float minDepth = static_cast<float>(mParams.minDepth), maxDepth = static_cast<float>(mParams.maxDepth);
    const float farthestFront = mParams.carveFreeSpace ? std::numeric_limits<float>::max() : static_cast<float>(trunc);
    stats.voxelsUpdated = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.size(), 16), size_t(0),
        [&](const tbb::blocked_range<size_t>& range, size_t count) {
            for (size_t i = range.begin(); i < range.end(); ++i)
                count += integrateLeafOnThisCpu(leaves[i], cam, depthData, colorData, minDepth, maxDepth,
                                                mParams.maxWeight, float(voxel), float(trunc), farthestFront);
            return count;
        },
        std::plus<size_t>());
    return stats;
}

} // namespace vdbpaint
