#include "vdbpaint/fusion/TsdfIntegrator.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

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
using RecordLeafT = openvdb::Int64Tree::LeafNodeType;
constexpr int kLeafDim = static_cast<int>(LeafT::DIM);

constexpr int kBrickDim = kLeafDim / 2; ///< a leaf is 2x2x2 bricks of 4^3 voxels

/// floor() as an int: without SSE4.1's roundss, std::floor compiles to a long emulation, and the
/// band sampling calls it three times a sample. @a v must be within int range.
inline int floorToInt(float v)
{
    const int i = static_cast<int>(v); // toward zero
    return i - (static_cast<float>(i) > v);
}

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
                // Four pixels at a time, without branches: this visits every pixel of the frame.
                Column farLanes{}, nearLanes = Column{} + maxDepth;
                float zFar = 0.0f, zNear = maxDepth;
                for (int v = v0; v < v1; ++v) {
                    const float* row = depth.ptr<float>(v);
                    int u = u0;
                    for (; u + 4 <= u1; u += 4) {
                        const Column z = loadColumn(row + u);
                        const ColumnMask valid = (z >= minDepth) & (z <= maxDepth);
                        farLanes = valid ? columnMax(farLanes, z) : farLanes;
                        nearLanes = valid ? columnMin(nearLanes, z) : nearLanes;
                    }
                    for (; u < u1; ++u)
                        if (measured(row[u])) {
                            zFar = std::max(zFar, row[u]);
                            zNear = std::min(zNear, row[u]);
                        }
                }
                for (int lane = 0; lane < 4; ++lane) {
                    zFar = std::max(zFar, farLanes[lane]);
                    zNear = std::min(zNear, nearLanes[lane]);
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

// A voxel's fusion record in the integrator's own tree: one int64 of four 16-bit lanes, weight x
// kWeightScale and red, green, blue x 65535 (0..1). 8 bytes a voxel against the 16 of the Scene's
// float weight and Vec3f colour, so the update moves 40 % fewer bytes; written to the Scene's
// grids by flush(). 16 bits hold the weight to 1/256 and a colour average to 1/257 of an 8-bit step.
constexpr float kWeightScale = 256.0f;
constexpr float kColorScale = 257.0f; ///< 8-bit value -> record units (255 -> 65535)
constexpr float kLargestWeight = 65535.0f / kWeightScale;

inline int64_t packRecord(float weight, const openvdb::Vec3f& color)
{
    const auto lane = [](float v) { return uint64_t(std::clamp(v + 0.5f, 0.0f, 65535.0f)); };
    return int64_t(lane(weight * kWeightScale) | lane(color[0] * 65535.0f) << 16 | lane(color[1] * 65535.0f) << 32 |
                   lane(color[2] * 65535.0f) << 48);
}
inline float recordWeight(int64_t record) { return float(uint64_t(record) & 0xFFFF) * (1.0f / kWeightScale); }
inline openvdb::Vec3f recordColor(int64_t record)
{
    const uint64_t r = uint64_t(record);
    return openvdb::Vec3f(float((r >> 16) & 0xFFFF), float((r >> 32) & 0xFFFF), float(r >> 48)) * (1.0f / 65535.0f);
}

struct LeafSet {
    uint8_t bricks;
    LeafT* sdf;
    RecordLeafT* records;
};

/// Weight of an observation one truncation behind the surface (the ramp's floor, > 0 so that a
/// voxel's first observation always counts).
constexpr float kMinBehindWeight = 0.05f;
/// 8 lanes of 16 bits: two voxel records, or one channel of 4 voxels and another channel of them.
using Lanes16 = uint16_t __attribute__((vector_size(16)));
/// Two records (w r g b, w r g b) and the next two -> (w w w w, r r r r), and back (self-inverse).
constexpr Lanes16 kFirstChannels = {0, 4, 8, 12, 1, 5, 9, 13};
/// The same two pairs of records -> (g g g g, b b b b), and back.
constexpr Lanes16 kSecondChannels = {2, 6, 10, 14, 3, 7, 11, 15};
inline Column lowLanes(Lanes16 v)
{
    return __builtin_convertvector(reinterpret_cast<ColumnIndex>(__builtin_shuffle(v, Lanes16{}, Lanes16{0, 8, 1, 8, 2, 8, 3, 8})), Column);
}
inline Column highLanes(Lanes16 v)
{
    return __builtin_convertvector(reinterpret_cast<ColumnIndex>(__builtin_shuffle(v, Lanes16{}, Lanes16{4, 8, 5, 8, 6, 8, 7, 8})), Column);
}
/// Rounds two columns of values in 0..65535 to (low, high) 16-bit lanes.
inline Lanes16 narrow(Column low, Column high)
{
    const ColumnIndex a = __builtin_convertvector(low + 0.5f, ColumnIndex), b = __builtin_convertvector(high + 0.5f, ColumnIndex);
    return __builtin_shuffle(reinterpret_cast<Lanes16>(a), reinterpret_cast<Lanes16>(b), Lanes16{0, 2, 4, 6, 8, 10, 12, 14});
}
/// Bit i set where lane i is true.
inline unsigned laneBits(ColumnMask m)
{
#if defined(__SSE__)
    return static_cast<unsigned>(_mm_movemask_ps(reinterpret_cast<__m128>(m))); // one instruction, not four extracts
#else
    return unsigned(m[0] & 1) | unsigned(m[1] & 2) | unsigned(m[2] & 4) | unsigned(m[3] & 8);
#endif
}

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
    int64_t* const records = leaf.records->buffer().data();
    const int w = cam.width;
    const int lastRgbWord = 3 * cam.width * cam.height - 4;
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
            // The column's 4 records, as lanes of weight and red, green and blue.
            Lanes16 pair0, pair1;
            std::memcpy(&pair0, records + offset0, sizeof pair0);
            std::memcpy(&pair1, records + offset0 + 2, sizeof pair1);
            const Lanes16 wr = __builtin_shuffle(pair0, pair1, kFirstChannels), gb = __builtin_shuffle(pair0, pair1, kSecondChannels);
            const Column w0 = lowLanes(wr) * (1.0f / kWeightScale);
            const Column total = w0 + wn;
            const Column inv1 = 1.0f / columnMax(total, Column{} + 1e-6f);
            const Column keep = on ? w0 * inv1 : Column{} + 1.0f, add = wn * inv1;
            const Column target = on ? columnMin(sd, Column{} + truncation) : Column{}; // sd may be NaN off the band
            storeColumn(sdf + offset0, loadColumn(sdf + offset0) * keep + add * target);
            const Column w1 = (on ? columnMin(total, Column{} + maxWeight) : w0) * kWeightScale; // w0 again: exact
            Lanes16 wrOut, gbOut;
            if constexpr (kColor) {
                // Each pixel's RGB in one 4-byte load, the three channels then split lane-wise.
                const auto rgbOf = [&](int p) {
                    const int at = std::min(3 * p, lastRgbWord); // the last pixel's word ends the image
                    uint32_t word;
                    std::memcpy(&word, colorData + at, sizeof word);
                    return int32_t(word >> (8 * (3 * p - at)));
                };
                const ColumnIndex rgb = {rgbOf(pixel[0]), rgbOf(pixel[1]), rgbOf(pixel[2]), rgbOf(pixel[3])};
                const Column addColor = add * kColorScale; // 8-bit pixel -> 16-bit record units
                const Column red = highLanes(wr) * keep + __builtin_convertvector(rgb & 0xFF, Column) * addColor;
                const Column green = lowLanes(gb) * keep + __builtin_convertvector((rgb >> 8) & 0xFF, Column) * addColor;
                const Column blue = highLanes(gb) * keep + __builtin_convertvector((rgb >> 16) & 0xFF, Column) * addColor;
                wrOut = narrow(w1, red);
                gbOut = narrow(green, blue);
            } else {
                wrOut = __builtin_shuffle(narrow(w1, w1), wr, Lanes16{0, 1, 2, 3, 12, 13, 14, 15});
                gbOut = gb;
            }
            pair0 = __builtin_shuffle(wrOut, gbOut, kFirstChannels);
            pair1 = __builtin_shuffle(wrOut, gbOut, kSecondChannels);
            std::memcpy(records + offset0, &pair0, sizeof pair0);
            std::memcpy(records + offset0 + 2, &pair1, sizeof pair1);
        }
      }
    }
    // Activity is set once per leaf rather than bit by bit in the loop.
    leaf.sdf->setValueMask(leaf.sdf->getValueMask() | touched);
    leaf.records->setValueMask(leaf.records->getValueMask() | touched);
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
    using namespace internal;
    if (!(params.minDepth >= 0 && params.minDepth < params.maxDepth))
        throw InputError(fmt::format("depth range {}-{} m is empty", params.minDepth, params.maxDepth));
    if (params.pixelStride < 1) throw InputError("pixel stride must be >= 1");
    if (!(params.maxWeight >= 1 && params.maxWeight <= kLargestWeight))
        throw InputError(fmt::format("max weight must be in 1-{:.0f}", std::floor(kLargestWeight)));
    // Records of what the scene holds already, so fusion continues from it.
    mRecords = std::make_unique<openvdb::Int64Tree>(int64_t(0));
    mRecords->topologyUnion(scene.weight->tree());
    mRecords->voxelizeActiveTiles();
    const openvdb::FloatTree& weightTree = scene.weight->tree();
    const openvdb::Vec3fTree& colorTree = scene.color->tree();
    openvdb::tree::LeafManager<openvdb::Int64Tree>(*mRecords).foreach([&](RecordLeafT& leaf, size_t) {
        const LeafT* weight = weightTree.probeConstLeaf(leaf.origin());
        const ColorLeafT* color = colorTree.probeConstLeaf(leaf.origin());
        for (openvdb::Index n = 0; n < RecordLeafT::SIZE; ++n)
            leaf.setValueOnly(n, packRecord(weight ? weight->getValue(n) : 0.0f, color ? color->getValue(n) : openvdb::Vec3f(0.0f)));
    });
    mRecordLeaves = mRecords->leafCount();
}

TsdfIntegrator::~TsdfIntegrator()
{
    if (mUnflushed.empty() && !mFlushAll) return;
    try {
        flush();
    } catch (const std::exception& e) {
        spdlog::error("fusion: weights and colours could not be written to the scene: {}", e.what());
    }
}

void TsdfIntegrator::flush()
{
    using namespace internal;
    std::vector<openvdb::Coord> origins;
    if (mFlushAll) {
        for (auto leaf = mRecords->cbeginLeaf(); leaf; ++leaf) origins.push_back(leaf->origin());
    } else {
        origins = std::move(mUnflushed);
        std::sort(origins.begin(), origins.end());
        origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
    }
    mUnflushed.clear();
    mFlushAll = false;

    struct Target {
        const RecordLeafT* records;
        LeafT* weight;
        ColorLeafT* color; ///< null: colour is not fused and the scene has none there
    };
    std::vector<Target> targets;
    targets.reserve(origins.size());
    openvdb::tree::ValueAccessor<openvdb::FloatTree> weightAcc(mScene.weight->tree());
    openvdb::tree::ValueAccessor<openvdb::Vec3fTree> colorAcc(mScene.color->tree());
    for (const openvdb::Coord& origin : origins)
        if (const RecordLeafT* records = mRecords->probeConstLeaf(origin))
            targets.push_back({records, weightAcc.touchLeaf(origin),
                               mParams.integrateColor ? colorAcc.touchLeaf(origin) : colorAcc.probeLeaf(origin)});
    tbb::parallel_for(tbb::blocked_range<size_t>(0, targets.size(), 64), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const Target& t = targets[i];
            const int64_t* records = t.records->buffer().data();
            float* weight = t.weight->buffer().data();
            for (openvdb::Index n = 0; n < RecordLeafT::SIZE; ++n) weight[n] = recordWeight(records[n]);
            t.weight->setValueMask(t.records->getValueMask());
            if (!t.color) continue;
            openvdb::Vec3f* color = t.color->buffer().data();
            for (openvdb::Index n = 0; n < RecordLeafT::SIZE; ++n) color[n] = recordColor(records[n]);
            t.color->setValueMask(t.records->getValueMask());
        }
    });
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

    // Pass 1: find the band's leaves in the sdf and record trees (in parallel: after the first
    // frames nearly all exist), then allocate the missing ones (serial: it changes the trees).
    const std::vector<BandLeaf> band = bandLeaves(frame, mParams, voxel, trunc);
    std::vector<LeafSet> leaves(band.size());
    {
        openvdb::FloatTree& sdfTree = mScene.sdf->tree();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, band.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
            openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree);
            openvdb::tree::ValueAccessor<openvdb::Int64Tree> recordAcc(*mRecords);
            for (size_t i = range.begin(); i < range.end(); ++i)
                leaves[i] = {band[i].bricks, sdfAcc.probeLeaf(band[i].origin), recordAcc.probeLeaf(band[i].origin)};
        });
        openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree);
        openvdb::tree::ValueAccessor<openvdb::Int64Tree> recordAcc(*mRecords);
        for (LeafSet& leaf : leaves) {
            if (leaf.sdf && leaf.records) continue;
            const openvdb::Coord origin = band[size_t(&leaf - leaves.data())].origin;
            if (!leaf.sdf) {
                leaf.sdf = sdfAcc.touchLeaf(origin);
                ++stats.newLeaves;
            }
            if (!leaf.records) {
                leaf.records = recordAcc.touchLeaf(origin);
                ++mRecordLeaves;
            }
        }
    }
    // Once more leaves wait than there are, flush() rewrites them all instead of sorting the list.
    if (!mFlushAll) for (const BandLeaf& b : band) mUnflushed.push_back(b.origin);
    if (mUnflushed.size() > mRecordLeaves) {
        mFlushAll = true;
        mUnflushed.clear();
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
