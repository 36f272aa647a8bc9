#include "vdbpaint/fusion/internal/BandAllocation.h"

#include "vdbpaint/fusion/internal/Column.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace vdbpaint::internal {

namespace {

using MaskAccessor = openvdb::tree::ValueAccessor<openvdb::MaskTree>;

/// floor() as an int: without SSE4.1's roundss, std::floor compiles to a long emulation, and the
/// band sampling calls it three times a sample. @a v must be within int range.
inline int floorToInt(float v)
{
    const int i = static_cast<int>(v); // toward zero
    return i - (static_cast<float>(i) > v);
}

/// Nearest and farthest valid depth of a block of pixels, metres; far is 0 when none is valid.
struct DepthRange {
    float near, far;
};

/// Marks the band's bricks as the active voxels of a mask tree at brick resolution (one voxel
/// per brick): consecutive samples mostly fall in the accessor's cached leaf, so a sample is a
/// bit set.
class BandMarker {
public:
    BandMarker(const RgbdFrame& frame, const FusionParams& params, double voxelSize, double truncation);

    /// Marks the bricks of the blocks in row @a blockRow of pixelStride x pixelStride pixel blocks.
    void markBlockRow(MaskAccessor& mask, int blockRow) const;

private:
    DepthRange depthRange(int u0, int u1, int v0, int v1) const;
    void markRay(MaskAccessor& mask, float u, float v, float z) const;
    bool measured(float z) const { return z >= mMinDepth && z <= mMaxDepth; }

    const cv::Mat& mDepth;
    float mFx, mFy, mCx, mCy; ///< intrinsics, pixels
    Eigen::Matrix3f mRotation; ///< camera -> world
    /// Camera centre in index space, shifted by half a voxel, so that truncation toward
    /// -infinity (floor) of a position gives the nearest voxel.
    Eigen::Vector3f mOrigin;
    float mVoxelsPerMetre;
    float mTruncation;  ///< metres
    float mSpacing;     ///< metres between a ray's samples
    int mSamplesAlongRay;
    float mMinDepth, mMaxDepth; ///< metres
    int mBlock;         ///< block side, pixels
    double mReach;      ///< pixels x metres: a block footprint of a brick's side at this depth x pixels
};

BandMarker::BandMarker(const RgbdFrame& frame, const FusionParams& params, double voxelSize, double truncation)
    : mDepth(frame.depth), mFx(static_cast<float>(frame.intrinsics.fx)), mFy(static_cast<float>(frame.intrinsics.fy)),
      mCx(static_cast<float>(frame.intrinsics.cx)), mCy(static_cast<float>(frame.intrinsics.cy)),
      mRotation(frame.cameraToWorld.linear().cast<float>()),
      mOrigin((frame.cameraToWorld.translation() / voxelSize).cast<float>() + Eigen::Vector3f::Constant(0.5f)),
      mVoxelsPerMetre(static_cast<float>(1.0 / voxelSize)), mTruncation(static_cast<float>(truncation)),
      mMinDepth(static_cast<float>(params.minDepth)), mMaxDepth(static_cast<float>(params.maxDepth)),
      mBlock(params.pixelStride)
{
    // Samples must be closer than a brick, across and along the rays, or a brick the band passes
    // through may be missed: blocks of pixelStride^2 pixels are sampled once when their footprint
    // is small enough, more densely when it is not (far away, low resolution).
    mReach = 0.75 * kBrickDim * voxelSize * frame.intrinsics.fx;
    mSamplesAlongRay = static_cast<int>(std::ceil(2.0 * truncation / (0.5 * kBrickDim * voxelSize))) + 1;
    mSpacing = 2.0f * mTruncation / float(mSamplesAlongRay - 1);
}

/// Four pixels at a time, without branches: this visits every pixel of the frame.
DepthRange BandMarker::depthRange(int u0, int u1, int v0, int v1) const
{
    Column farLanes{}, nearLanes = Column{} + mMaxDepth;
    DepthRange z{mMaxDepth, 0.0f};
    for (int v = v0; v < v1; ++v) {
        const float* row = mDepth.ptr<float>(v);
        int u = u0;
        for (; u + kBrickDim <= u1; u += kBrickDim) {
            const Column d = loadColumn(row + u);
            const ColumnMask valid = (d >= mMinDepth) & (d <= mMaxDepth);
            farLanes = valid ? columnMax(farLanes, d) : farLanes;
            nearLanes = valid ? columnMin(nearLanes, d) : nearLanes;
        }
        for (; u < u1; ++u)
            if (measured(row[u])) {
                z.far = std::max(z.far, row[u]);
                z.near = std::min(z.near, row[u]);
            }
    }
    for (int lane = 0; lane < kBrickDim; ++lane) {
        z.far = std::max(z.far, farLanes[lane]);
        z.near = std::min(z.near, nearLanes[lane]);
    }
    return z;
}

/// Marks the bricks along the ray through pixel (u, v) from z - truncation to z + truncation.
void BandMarker::markRay(MaskAccessor& mask, float u, float v, float z) const
{
    // Points along the ray, in index space: start + s * step (incremental, in float: exact enough
    // for index coordinates far below 2^24).
    const Eigen::Vector3f ray = mRotation * Eigen::Vector3f((u - mCx) / mFx, (v - mCy) / mFy, 1.0f) * mVoxelsPerMetre;
    Eigen::Vector3f w = ray * (z - mTruncation) + mOrigin;
    const Eigen::Vector3f step = ray * mSpacing;
    for (int s = 0; s < mSamplesAlongRay; ++s, w += step)
        mask.setValueOn(openvdb::Coord(floorToInt(w.x()), floorToInt(w.y()), floorToInt(w.z())) >> kBrickLog2Dim);
}

void BandMarker::markBlockRow(MaskAccessor& mask, int blockRow) const
{
    const int v0 = blockRow * mBlock, v1 = std::min(mDepth.rows, v0 + mBlock);
    for (int u0 = 0; u0 < mDepth.cols; u0 += mBlock) {
        const int u1 = std::min(mDepth.cols, u0 + mBlock);
        // The block's farthest valid depth sets the spacing (the footprint grows with depth).
        const DepthRange z = depthRange(u0, u1, v0, v1);
        if (z.far == 0.0f) continue; // nothing valid in the block
        const int step = std::clamp(static_cast<int>(mReach / z.far), 1, mBlock);
        if (step == mBlock) {
            // One ray through the block's centre; a second where its depths span more than the
            // band (an occluding edge), so both surfaces are covered.
            const float uc = 0.5f * float(u0 + u1 - 1), vc = 0.5f * float(v0 + v1 - 1);
            if (z.far - z.near > mTruncation) {
                markRay(mask, uc, vc, z.far);
                markRay(mask, uc, vc, z.near);
            } else {
                markRay(mask, uc, vc, 0.5f * (z.near + z.far));
            }
        } else {
            for (int v = v0; v < v1; v += step)
                for (int u = u0; u < u1; u += step) {
                    const float d = mDepth.ptr<float>(v)[u];
                    if (measured(d)) markRay(mask, float(u), float(v), d);
                }
        }
    }
}

/// The leaves of a brick mask, with their bricks, in the mask's order. A mask leaf (8^3 bricks)
/// holds 4^3 whole grid leaves of 2^3 bricks each.
std::vector<BandLeaf> leavesOfMask(const openvdb::MaskTree& mask)
{
    using MaskLeafT = openvdb::MaskTree::LeafNodeType;
    constexpr openvdb::Index kLog2Leaves = MaskLeafT::LOG2DIM - kLeafBrickLog2Dim; ///< grid leaves a mask leaf's side, log2
    constexpr int kLeavesDim = 1 << kLog2Leaves;
    constexpr int kLeafDim = static_cast<int>(LeafT::DIM);
    std::vector<BandLeaf> leaves;
    for (auto maskLeaf = mask.cbeginLeaf(); maskLeaf; ++maskLeaf) {
        const openvdb::Coord& o = maskLeaf->origin(); // brick index space
        const openvdb::Coord first(o.x() * kBrickDim, o.y() * kBrickDim, o.z() * kBrickDim);
        std::array<uint8_t, kLeavesDim * kLeavesDim * kLeavesDim> bricks{};
        for (auto it = maskLeaf->cbeginValueOn(); it; ++it) {
            const openvdb::Coord brick = it.getCoord() - o;
            bricks[size_t(cubeOffset(brick >> kLeafBrickLog2Dim, kLog2Leaves))] |=
                static_cast<uint8_t>(1u << cubeOffset(brick & (kLeafBrickDim - 1), kLeafBrickLog2Dim));
        }
        for (int x = 0; x < kLeavesDim; ++x)
            for (int y = 0; y < kLeavesDim; ++y)
                for (int z = 0; z < kLeavesDim; ++z)
                    if (const uint8_t b = bricks[size_t(cubeOffset(openvdb::Coord(x, y, z), kLog2Leaves))])
                        leaves.push_back({first.offsetBy(x * kLeafDim, y * kLeafDim, z * kLeafDim), b});
    }
    return leaves;
}

} // namespace

std::vector<BandLeaf> bandLeaves(const RgbdFrame& frame, const FusionParams& params, double voxelSize,
                                 double truncation)
{
    const BandMarker marker(frame, params, voxelSize, truncation);
    const int blockRows = (frame.depth.rows + params.pixelStride - 1) / params.pixelStride;
    // One mask tree per thread, then their union.
    tbb::enumerable_thread_specific<openvdb::MaskTree> local;
    tbb::parallel_for(tbb::blocked_range<int>(0, blockRows, 4), [&](const tbb::blocked_range<int>& range) {
        MaskAccessor mask(local.local());
        for (int row = range.begin(); row < range.end(); ++row) marker.markBlockRow(mask, row);
    });
    // In the mask tree's order consecutive leaves are neighbours in space, so the integration
    // finds the leaf buffers and image rows they share in cache.
    auto mask = local.begin();
    if (mask == local.end()) return {};
    for (auto other = std::next(mask); other != local.end(); ++other) mask->topologyUnion(*other);
    return leavesOfMask(*mask);
}

} // namespace vdbpaint::internal
