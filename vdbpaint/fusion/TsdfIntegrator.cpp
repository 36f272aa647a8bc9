#include "vdbpaint/fusion/TsdfIntegrator.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/fusion/internal/BandAllocation.h"
#include "vdbpaint/fusion/internal/FusionRecord.h"
#include "vdbpaint/fusion/internal/IntegrationKernel.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <bitset>
#include <cmath>
#include <limits>
#include <vector>

namespace vdbpaint {

namespace internal {

/// @throw FrameError naming the frame where the integrator cannot read it.
void checkFrame(const RgbdFrame& frame)
{
    if (frame.depth.type() != CV_32FC1 || frame.depth.empty())
        throw FrameError(fmt::format("{}: depth must be a non-empty 32-bit float image", frame.name));
    if (!frame.color.empty() && (frame.color.size() != frame.depth.size() || frame.color.type() != CV_8UC3))
        throw FrameError(fmt::format("{}: colour is {}x{}, depth is {}x{}", frame.name, frame.color.cols,
                                     frame.color.rows, frame.depth.cols, frame.depth.rows));
    if (!frame.intrinsics.valid()) throw FrameError(fmt::format("{}: invalid intrinsics", frame.name));
    const Intrinsics& k = frame.intrinsics;
    if (!(k.cx >= -0.5 && k.cx <= k.width - 0.5 && k.cy >= -0.5 && k.cy <= k.height - 0.5))
        throw InputError(fmt::format("{}: the principal point ({}, {}) lies outside the {}x{} depth image: the intrinsics "
                                     "are not this camera's (give --intrinsics fx,fy,cx,cy)",
                                     frame.name, k.cx, k.cy, k.width, k.height));
}

/// An upper bound of the bytes the band of @a frame allocates, were no leaf of it allocated yet:
/// per valid pixel (every 4th in x and y), the voxels of its frustum within a truncation of the
/// depth, plus two leaves' depth (16 voxels) of its footprint for the leaves the band cuts
/// partly, at 12 bytes a voxel while fusing (sdf and record) and 16 more in the scene's weight
/// and colour grids.
double bandBytesUpperBound(const RgbdFrame& frame, const FusionParams& params, double voxel, double trunc)
{
    constexpr int kStep = 4;
    const double pixel = double(kStep * kStep) / (frame.intrinsics.fx * frame.intrinsics.fy);
    double voxels = 0.0;
    for (int y = 0; y < frame.depth.rows; y += kStep) {
        const float* row = frame.depth.ptr<float>(y);
        for (int x = 0; x < frame.depth.cols; x += kStep) {
            const double z = row[x];
            if (!(z >= params.minDepth && z <= params.maxDepth)) continue;
            const double near = std::max(z - trunc, 0.0), far = z + trunc;
            const double volume = (far * far * far - near * near * near) / 3.0 * pixel;
            voxels += volume / (voxel * voxel * voxel) + z * z * pixel / (voxel * voxel) * 16.0;
        }
    }
    return voxels * 28.0;
}

/// @throw InputError when one frame's band alone would exceed the memory budget.
void checkBandMemory(const RgbdFrame& frame, const FusionParams& params, double voxel, double trunc)
{
    requireMemory(bandBytesUpperBound(frame, params, voxel, trunc),
                  fmt::format("{}: fusing this frame at {} m voxels and {} m truncation", frame.name, voxel, trunc),
                  "use a larger --voxel or a smaller --trunc (the default is 4 voxels)");
}

/// The band's leaves in the sdf and record trees, those missing allocated.
struct BandLeafSets {
    std::vector<LeafSet> leaves; ///< in the band's order
    size_t newSdfLeaves = 0;
    size_t newRecordLeaves = 0;
};

/// Finds the band's leaves in parallel (after the first frames nearly all exist), then allocates
/// the missing ones (serial: it changes the trees).
BandLeafSets findOrAllocate(const std::vector<BandLeaf>& band, openvdb::FloatTree& sdfTree, openvdb::Int64Tree& recordTree)
{
    BandLeafSets out;
    out.leaves.resize(band.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, band.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
        openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree);
        openvdb::tree::ValueAccessor<openvdb::Int64Tree> recordAcc(recordTree);
        for (size_t i = range.begin(); i < range.end(); ++i)
            out.leaves[i] = {band[i].bricks, sdfAcc.probeLeaf(band[i].origin), recordAcc.probeLeaf(band[i].origin)};
    });
    openvdb::tree::ValueAccessor<openvdb::FloatTree> sdfAcc(sdfTree);
    openvdb::tree::ValueAccessor<openvdb::Int64Tree> recordAcc(recordTree);
    for (size_t i = 0; i < band.size(); ++i) {
        LeafSet& leaf = out.leaves[i];
        if (!leaf.sdf) {
            leaf.sdf = sdfAcc.touchLeaf(band[i].origin);
            ++out.newSdfLeaves;
        }
        if (!leaf.records) {
            leaf.records = recordAcc.touchLeaf(band[i].origin);
            ++out.newRecordLeaves;
        }
    }
    return out;
}

/// @a frame with its camera pose relative to @a scene's index origin, so that the band and the
/// kernel map between metres and voxels by the voxel size alone (world = origin + voxel * ijk).
RgbdFrame relativeToIndexOrigin(const RgbdFrame& frame, const Scene& scene)
{
    RgbdFrame local = frame;
    const openvdb::Vec3d origin = scene.indexOrigin();
    local.cameraToWorld.pretranslate(-Eigen::Vector3d(origin.x(), origin.y(), origin.z()));
    return local;
}

/// The frame as the kernel reads it; @a depth and @a color are the frame's images, contiguous.
KernelFrame kernelFrame(const RgbdFrame& frame, const cv::Mat& depth, const cv::Mat& color, const FusionParams& params,
                        double voxelSize, double truncation)
{
    KernelFrame k;
    const Pose worldToCamera = frame.cameraToWorld.inverse();
    k.rotation = worldToCamera.linear().cast<float>();
    k.translation = worldToCamera.translation().cast<float>();
    const Intrinsics& i = frame.intrinsics;
    k.toPixel << float(i.fx), 0, float(i.cx), 0, float(i.fy), float(i.cy), 0, 0, 1;
    k.width = depth.cols;
    k.height = depth.rows;
    k.depth = depth.ptr<float>();
    k.color = params.integrateColor && !color.empty() ? color.ptr<uint8_t>() : nullptr;
    k.minDepth = static_cast<float>(params.minDepth);
    k.maxDepth = static_cast<float>(params.maxDepth);
    k.maxWeight = params.maxWeight;
    k.voxelSize = static_cast<float>(voxelSize);
    k.truncation = static_cast<float>(truncation);
    k.farthestFront = params.carveFreeSpace ? std::numeric_limits<float>::max() : k.truncation;
    return k;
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
    if (mImageSize.empty()) mImageSize = frame.depth.size();
    else if (frame.depth.size() != mImageSize)
        throw FrameError(fmt::format("{}: the depth image is {}x{}, the frames before it {}x{} (one camera, one size)",
                                     frame.name, frame.depth.cols, frame.depth.rows, mImageSize.width, mImageSize.height));
    checkFrame(frame);
    const cv::Mat depth = frame.depth.isContinuous() ? frame.depth : frame.depth.clone();
    const cv::Mat color = frame.color.empty() || frame.color.isContinuous() ? frame.color : frame.color.clone();
    const RgbdFrame local = relativeToIndexOrigin(frame, mScene);
    const double voxel = mScene.voxelSize();
    const double trunc = mScene.truncation();
    checkBandMemory(local, mParams, voxel, trunc);

    // Pass 1: the band's leaves, allocated where missing.
    const std::vector<BandLeaf> band = bandLeaves(local, mParams, voxel, trunc);
    const BandLeafSets sets = findOrAllocate(band, mScene.sdf->tree(), *mRecords);
    mRecordLeaves += sets.newRecordLeaves;
    // Once more leaves wait than there are, flush() rewrites them all instead of sorting the list.
    if (!mFlushAll) for (const BandLeaf& b : band) mUnflushed.push_back(b.origin);
    if (mUnflushed.size() > mRecordLeaves) {
        mFlushAll = true;
        mUnflushed.clear();
    }
    IntegrationStats stats;
    stats.leaves = sets.leaves.size();
    stats.newLeaves = sets.newSdfLeaves;
    for (const LeafSet& l : sets.leaves) stats.bricks += std::bitset<kLeafBricks>(l.bricks).count();

    // Pass 2: one task per group of leaves, in the band's order (neighbours in space, which keeps
    // the leaf buffers and image rows they share in cache); leaves are disjoint, so no locking.
    const KernelFrame kernel = kernelFrame(local, depth, color, mParams, voxel, trunc);
    stats.voxelsUpdated = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, sets.leaves.size(), 16), size_t(0),
        [&](const tbb::blocked_range<size_t>& range, size_t count) {
            for (size_t i = range.begin(); i < range.end(); ++i) count += integrateLeaf(sets.leaves[i], kernel);
            return count;
        },
        std::plus<size_t>());
    return stats;
}

} // namespace vdbpaint
