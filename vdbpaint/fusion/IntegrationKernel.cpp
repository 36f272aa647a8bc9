#include "vdbpaint/fusion/internal/IntegrationKernel.h"

#include "vdbpaint/fusion/internal/Column.h"
#include "vdbpaint/fusion/internal/FusionRecord.h"

#include <algorithm>
#include <cstring>

namespace vdbpaint::internal {

namespace {

/// Weight of an observation one truncation behind the surface (the ramp's floor, > 0 so that a
/// voxel's first observation always counts).
constexpr float kMinBehindWeight = 0.05f;

/// 8 lanes of 16 bits: two voxel records, or one channel of 4 voxels and another channel of them.
using Lanes16 = uint16_t __attribute__((vector_size(16)));
/// Two records (w r g b, w r g b) and the next two -> (w w w w, r r r r), and back (self-inverse).
inline Lanes16 firstChannels(Lanes16 a, Lanes16 b) { return __builtin_shufflevector(a, b, 0, 4, 8, 12, 1, 5, 9, 13); }
/// The same two pairs of records -> (g g g g, b b b b), and back.
inline Lanes16 secondChannels(Lanes16 a, Lanes16 b) { return __builtin_shufflevector(a, b, 2, 6, 10, 14, 3, 7, 11, 15); }
inline Column lowLanes(Lanes16 v)
{
    return __builtin_convertvector(reinterpret_cast<ColumnIndex>(__builtin_shufflevector(v, Lanes16{}, 0, 8, 1, 8, 2, 8, 3, 8)), Column);
}
inline Column highLanes(Lanes16 v)
{
    return __builtin_convertvector(reinterpret_cast<ColumnIndex>(__builtin_shufflevector(v, Lanes16{}, 4, 8, 5, 8, 6, 8, 7, 8)), Column);
}
/// Rounds two columns of values in 0..65535 to (low, high) 16-bit lanes.
inline Lanes16 narrow(Column low, Column high)
{
    const ColumnIndex a = __builtin_convertvector(low + 0.5f, ColumnIndex), b = __builtin_convertvector(high + 0.5f, ColumnIndex);
    return __builtin_shufflevector(reinterpret_cast<Lanes16>(a), reinterpret_cast<Lanes16>(b), 0, 2, 4, 6, 8, 10, 12, 14);
}

/// The frame and leaf constants of the column loop, held in registers.
struct LeafConstants {
    /// Pixel coordinates are (A / Z, B / Z) with A = fx X + cx Z, B = fy Y + cy Z; A, B and Z are
    /// linear in the voxel index, so the loop only adds increments and divides once.
    Eigen::Vector3f base; ///< (A, B, Z) of the leaf's origin voxel
    Eigen::Matrix3f step; ///< (A, B, Z) increments per voxel along x, y and z (columns)
    const float* depth;
    const uint8_t* color;
    int width;
    int lastRgbWord; ///< the last 4-byte word of the colour image starts here
    float maxU, maxV; ///< pixel coordinates at and beyond these are outside the image
    float lastU, lastV;
    float nearZ; ///< voxels nearer than this cannot reach valid depth; it also keeps 1/Z away from Z <= 0
    float minDepth, maxDepth, truncation, invTruncation, farthestFront, maxWeight;
};

__attribute__((always_inline)) inline LeafConstants leafConstants(const openvdb::Coord& o, const KernelFrame& frame)
{
    LeafConstants c;
    const float voxelSize = frame.voxelSize;
    const Eigen::Vector3f originWorld(o.x() * voxelSize, o.y() * voxelSize, o.z() * voxelSize);
    const Eigen::Matrix3f& toPixel = frame.toPixel;
    c.base = toPixel * (frame.rotation * originWorld + frame.translation);
    c.step = toPixel * frame.rotation * voxelSize;
    c.depth = frame.depth;
    c.color = frame.color;
    c.width = frame.width;
    c.lastRgbWord = 3 * frame.width * frame.height - 4;
    c.maxU = float(frame.width) - 0.5f;
    c.maxV = float(frame.height) - 0.5f;
    c.lastU = float(frame.width - 1);
    c.lastV = float(frame.height - 1);
    c.nearZ = frame.minDepth - frame.truncation;
    c.minDepth = frame.minDepth;
    c.maxDepth = frame.maxDepth;
    c.truncation = frame.truncation;
    c.invTruncation = 1.0f / frame.truncation;
    c.farthestFront = frame.farthestFront;
    c.maxWeight = frame.maxWeight;
    return c;
}

/// A brick column projected into the depth image.
struct ColumnSample {
    ColumnIndex pixel; ///< each voxel's pixel (clamped into the image)
    Column sd;         ///< measured depth minus the voxel's depth, metres
    ColumnMask on;     ///< voxels to update: in the image and within the band of valid depth
};

/// Projects the column of voxels (x, y, z..z+3) and gathers their depths, without branches on
/// which of them pass (that is data-dependent: branching on it mispredicts).
__attribute__((always_inline)) inline ColumnSample sampleColumn(const LeafConstants& c, int x, int y, int z)
{
    const Eigen::Vector3f q = c.base + c.step.col(0) * float(x) + c.step.col(1) * float(y) + c.step.col(2) * float(z);
    const Column A = q.x() + c.step(0, 2) * kColumnIndex, B = q.y() + c.step(1, 2) * kColumnIndex,
                 Z = q.z() + c.step(2, 2) * kColumnIndex;
    const Column invZ = 1.0f / columnMax(Z, Column{} + 1e-3f);
    const Column uf = A * invZ, vf = B * invZ;
    const ColumnMask inside = (Z >= c.nearZ) & (uf >= -0.5f) & (vf >= -0.5f) & (uf < c.maxU) & (vf < c.maxV);
    if (!laneBits(inside)) return ColumnSample{ColumnIndex{}, Column{}, ColumnMask{}};
    // Clamped before the conversion, so lanes outside the image stay in int range.
    const ColumnIndex pu = __builtin_convertvector(columnMin(columnMax(uf + 0.5f, Column{}), Column{} + c.lastU), ColumnIndex);
    const ColumnIndex pv = __builtin_convertvector(columnMin(columnMax(vf + 0.5f, Column{}), Column{} + c.lastV), ColumnIndex);
    const ColumnIndex pixel = pv * c.width + pu;
    const Column d = {c.depth[pixel[0]], c.depth[pixel[1]], c.depth[pixel[2]], c.depth[pixel[3]]};
    const Column sd = d - Z;
    const ColumnMask on = inside & (d >= c.minDepth) & (d <= c.maxDepth) & (sd >= -c.truncation) & (sd <= c.farthestFront);
    return ColumnSample{pixel, sd, on};
}

/// The 8-bit colours of the column's pixels blended into its records' colour lanes: (weight,
/// red) into @a wr, (green, blue) into @a gb. @a keep and @a add weigh the old and new values.
__attribute__((always_inline)) inline void blendColor(const LeafConstants& c, const ColumnIndex& pixel, Column w1,
                                                      Column keep, Column add, Lanes16& wr, Lanes16& gb)
{
    // Each pixel's RGB in one 4-byte load, the three channels then split lane-wise.
    const auto rgbOf = [&](int p) {
        const int at = std::min(3 * p, c.lastRgbWord); // the last pixel's word ends the image
        uint32_t word;
        std::memcpy(&word, c.color + at, sizeof word);
        return int32_t(word >> (8 * (3 * p - at)));
    };
    const ColumnIndex rgb = {rgbOf(pixel[0]), rgbOf(pixel[1]), rgbOf(pixel[2]), rgbOf(pixel[3])};
    const Column addColor = add * kColorScale; // 8-bit pixel -> 16-bit record units
    const Column red = highLanes(wr) * keep + __builtin_convertvector(rgb & 0xFF, Column) * addColor;
    const Column green = lowLanes(gb) * keep + __builtin_convertvector((rgb >> 8) & 0xFF, Column) * addColor;
    const Column blue = highLanes(gb) * keep + __builtin_convertvector((rgb >> 16) & 0xFF, Column) * addColor;
    wr = narrow(w1, red);
    gb = narrow(green, blue);
}

/// Updates the column's signed distances at @a sdf and records at @a records where @a s is on.
/// A lane that is off keeps its values exactly: keep 1, add 0.
template <bool kColor>
__attribute__((always_inline)) inline void updateColumn(const LeafConstants& c, const ColumnSample& s, float* sdf,
                                                        int64_t* records)
{
    // Curless & Levoy: full weight in front of the measured surface, ramping down behind it,
    // where the measurement says least about the voxel.
    const Column ramp = columnMin(Column{} + 1.0f, columnMax(Column{} + kMinBehindWeight, 1.0f + s.sd * c.invTruncation));
    const Column wn = s.on ? ramp : Column{};
    // The column's 4 records, as lanes of weight and red, green and blue.
    Lanes16 pair0, pair1;
    std::memcpy(&pair0, records, sizeof pair0);
    std::memcpy(&pair1, records + 2, sizeof pair1);
    Lanes16 wr = firstChannels(pair0, pair1), gb = secondChannels(pair0, pair1);
    const Column w0 = lowLanes(wr) * (1.0f / kWeightScale);
    const Column total = w0 + wn;
    const Column inv1 = 1.0f / columnMax(total, Column{} + 1e-6f);
    const Column keep = s.on ? w0 * inv1 : Column{} + 1.0f, add = wn * inv1;
    const Column target = s.on ? columnMin(s.sd, Column{} + c.truncation) : Column{}; // sd may be NaN off the band
    storeColumn(sdf, loadColumn(sdf) * keep + add * target);
    const Column w1 = (s.on ? columnMin(total, Column{} + c.maxWeight) : w0) * kWeightScale; // w0 again: exact
    if constexpr (kColor) blendColor(c, s.pixel, w1, keep, add, wr, gb);
    else wr = __builtin_shufflevector(narrow(w1, w1), wr, 0, 1, 2, 3, 12, 13, 14, 15);
    pair0 = firstChannels(wr, gb);
    pair1 = secondChannels(wr, gb);
    std::memcpy(records, &pair0, sizeof pair0);
    std::memcpy(records + 2, &pair1, sizeof pair1);
}

/// One leaf; templated on colour so the colour-free path carries no per-voxel branch.
template <bool kColor>
__attribute__((always_inline)) inline size_t integrateLeafWith(const LeafSet& leaf, const KernelFrame& frame)
{
    const LeafConstants c = leafConstants(leaf.sdf->origin(), frame);
    float* const sdf = leaf.sdf->buffer().data();
    int64_t* const records = leaf.records->buffer().data();
    LeafT::NodeMaskType touched;
    for (int brick = 0; brick < kLeafBricks; ++brick) {
        if (!(leaf.bricks & (1u << brick))) continue;
        const openvdb::Coord b = brickOrigin(brick);
        for (int x = b.x(); x < b.x() + kBrickDim; ++x)
            for (int y = b.y(); y < b.y() + kBrickDim; ++y) {
                const ColumnSample s = sampleColumn(c, x, y, b.z());
                const unsigned valid = laneBits(s.on);
                if (!valid) continue;
                const openvdb::Index offset = LeafT::coordToOffset(openvdb::Coord(x, y, b.z()));
                // The column's voxels are consecutive bits of the mask word of their z-row.
                touched.getWord<uint8_t>(offset / LeafT::DIM) |= static_cast<uint8_t>(valid << b.z());
                updateColumn<kColor>(c, s, sdf + offset, records + offset);
            }
    }
    // Activity is set once per leaf rather than bit by bit in the loop.
    leaf.sdf->setValueMask(leaf.sdf->getValueMask() | touched);
    leaf.records->setValueMask(leaf.records->getValueMask() | touched);
    return touched.countOn(); // a voxel is updated at most once a frame
}

} // namespace

// Two builds where GCC targets x86-64: AVX2 + FMA (x86-64-v3) and the baseline.
// Not under ThreadSanitizer: the load-time resolvers would run instrumented before its runtime.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define VDBPAINT_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define VDBPAINT_CPU_CLONES
#endif

VDBPAINT_CPU_CLONES size_t integrateLeaf(const LeafSet& leaf, const KernelFrame& frame)
{
    return frame.color ? integrateLeafWith<true>(leaf, frame) : integrateLeafWith<false>(leaf, frame);
}

} // namespace vdbpaint::internal
