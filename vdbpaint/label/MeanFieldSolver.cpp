#include "vdbpaint/label/MeanFieldSolver.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/label/internal/BandLeaf.h"
#include "vdbpaint/label/internal/IsotropicStencil.h"
#include "vdbpaint/label/internal/MeanFieldSchedule.h"
#include "vdbpaint/label/internal/MessageKernels.h"
#include "vdbpaint/label/internal/SegmentSupport.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <fmt/format.h>
#include <openvdb/tools/GridOperators.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace vdbpaint {

using internal::BandLeaf;
using internal::kLeafDim;
using internal::kLeafVoxels;
using internal::leafStep;
using internal::QLeaf;
using internal::StencilOffset;
using internal::Vec3Leaf;

namespace {

/// exp(-x) for x >= 0 from a table (step 1/128, 0 beyond 16): the kernels are evaluated for every
/// neighbour when the weights are cached.
class NegExpTable {
public:
    static constexpr int kPerUnit = 128, kSize = 16 * kPerUnit;
    NegExpTable()
    {
        for (int i = 0; i < kSize; ++i) mValues[i] = std::exp(-(i + 0.5f) / kPerUnit);
    }
    float operator()(float x) const { return x < 16.0f ? mValues[static_cast<int>(x * kPerUnit)] : 0.0f; }

private:
    std::array<float, kSize> mValues;
};
const NegExpTable negExp;

/// What the weight cache reads of one neighbouring leaf.
struct NeighbourLeaf {
    const LeafMask* band = nullptr; ///< null: no band leaf there
    const openvdb::Vec3f* color = nullptr;
    const openvdb::Vec3f* normal = nullptr;
};

/// lambda_ij in 8 bits: 0 = no band neighbour, else 1 + round(254 lambda / lambda_max).
inline uint8_t encodeEdge(float lambda, float lambdaMax)
{
    const float unit = lambdaMax > 0.0f ? std::min(lambda / lambdaMax, 1.0f) : 0.0f;
    return static_cast<uint8_t>(1 + static_cast<int>(unit * 254.0f + 0.5f));
}

void checkParams(const MeanFieldParams& params, double voxel)
{
    if (!(params.radius >= voxel)) throw InputError(fmt::format("mean-field radius {} m is below the voxel size {} m", params.radius, voxel));
    if (!(params.sigmaP > 0 && params.sigmaA > 0 && params.sigmaN > 0)) throw InputError("mean-field kernel widths must be positive");
    if (!(params.thetaP >= 0 && params.thetaA >= 0 && params.thetaN >= 0 && params.thetaBackground >= 0))
        throw InputError("mean-field weights must be >= 0");
    if (params.fastStencilSize < 6) throw InputError("fast stencil size must be >= 6");
    if (!(params.thetaSegment >= 0)) throw InputError("the segment term's weight must be >= 0");
    if (!std::isfinite(params.thetaP + params.thetaA + params.thetaN + params.thetaBackground + params.thetaSegment +
                       params.sigmaP + params.sigmaA + params.sigmaN + params.radius))
        throw InputError("mean-field weights, widths and radius must be finite numbers");
    if (!(params.confidence >= 0)) throw InputError("mean-field --confidence must be a number >= 0");
    if (!(params.thetaGeodesic >= 0) || !std::isfinite(params.thetaGeodesic)) throw InputError("the geodesic prior's weight must be >= 0");
    if (params.thetaGeodesic > 0) checkGeodesicParams(params.geodesic);
}

/// Refuses, before anything is allocated, a radius whose neighbourhood would not fit in memory:
/// the whole ball of offsets is built (then sampled for the fast solver), each band voxel keeps
/// one byte per stencil offset, and each leaf a table of the leaves within reach.
void checkMemory(const MeanFieldParams& params, double voxel, const Scene& scene)
{
    const double reach = std::floor(params.radius / voxel);
    const double ball = 4.0 / 3.0 * M_PI * reach * reach * reach;
    const double stencil = params.method == MeanFieldMethod::Fast ? std::min(ball, double(params.fastStencilSize)) : ball;
    const double reachLeaves = std::ceil(reach / kLeafDim);
    const double cells = std::pow(2.0 * reachLeaves + 1.0, 3.0);
    const double leaves = double(scene.sdf->tree().leafCount());
    const double bytes = ball * 28.0 + stencil * 512.0 * 4.0 + double(scene.activeVoxelCount()) * stencil +
                         leaves * cells * 4.0;
    requireMemory(bytes, fmt::format("mean-field with a {} m radius ({:.0f} neighbours per voxel)", params.radius, stencil),
                  "use a smaller --radius (the paper: 0.06) or the fast solver");
}

/// Per stencil offset, its index step in a padded Q block of padding @a padding (see PaddedQFill),
/// in whole groups of 8: the vector kernel's last group reads the voxel itself there (lambda 0).
std::vector<int32_t> paddedOffsets(const std::vector<StencilOffset>& stencil, int padding)
{
    const int side = kLeafDim + 2 * padding;
    std::vector<int32_t> offsets;
    for (const StencilOffset& o : stencil) offsets.push_back((o.dx * side + o.dy) * side + o.dz);
    offsets.resize((offsets.size() + 7) / 8 * 8, 0);
    return offsets;
}

/// Per (leaf offset n, stencil offset o): (neighbour-leaf table index << 16) | offset in that leaf.
std::vector<uint32_t> stencilHops(const std::vector<StencilOffset>& stencil, int reachLeaves)
{
    std::vector<uint32_t> hops;
    for (int n = 0; n < kLeafVoxels; ++n)
        for (const StencilOffset& o : stencil) {
            const openvdb::Coord c = QLeaf::offsetToLocalCoord(openvdb::Index(n)) + openvdb::Coord(o.dx, o.dy, o.dz);
            const int table = internal::neighbourCell(openvdb::Coord(leafStep(c.x()), leafStep(c.y()), leafStep(c.z())), reachLeaves);
            hops.push_back(uint32_t(table) << 16 | uint32_t(QLeaf::coordToOffset(c)));
        }
    return hops;
}

/// Makes the topology of @a scene's Q follow its band (active sdf voxels with |sdf| < truncation):
/// new voxels start empty (their first step sets them from the unary), voxels that left the band
/// are switched off. Returns the boxes of the leaves that changed (not pointers: leaves that
/// emptied are pruned).
std::vector<openvdb::CoordBBox> followBand(Scene& scene)
{
    const float trunc = static_cast<float>(scene.truncation());
    openvdb::Int64Tree& qTree = scene.labelQ->tree();
    openvdb::tree::LeafManager<const openvdb::FloatTree> sdfLeaves(scene.sdf->tree());
    std::vector<LeafMask> bandMasks(sdfLeaves.leafCount());
    sdfLeaves.foreach([&](const internal::FloatLeaf& leaf, size_t i) {
        LeafMask m;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (std::abs(*it) < trunc) m.setOn(it.pos());
        bandMasks[i] = m;
    });
    std::vector<openvdb::CoordBBox> changed;
    for (auto it = qTree.beginLeaf(); it; ++it)
        if (!scene.sdf->tree().probeConstLeaf(it->origin())) {
            it->setValuesOff();
            changed.push_back(it->getNodeBoundingBox());
        }
    for (size_t i = 0; i < sdfLeaves.leafCount(); ++i) {
        if (bandMasks[i].isOff() && !qTree.probeConstLeaf(sdfLeaves.leaf(i).origin())) continue;
        QLeaf* q = qTree.touchLeaf(sdfLeaves.leaf(i).origin());
        if (q->getValueMask() == bandMasks[i]) continue;
        const LeafMask leaving = q->getValueMask() & !bandMasks[i], entering = bandMasks[i] & !q->getValueMask();
        for (auto off = leaving.beginOn(); off; ++off) q->setValueOff(off.pos(), 0);
        for (auto on = entering.beginOn(); on; ++on) q->setValueOn(on.pos(), 0);
        changed.push_back(q->getNodeBoundingBox());
    }
    openvdb::tools::pruneInactive(qTree);
    return changed;
}

/// Unit normals from the sdf gradient (OpenVDB's leaf-parallel operator).
openvdb::Vec3fGrid::Ptr unitNormals(const openvdb::FloatGrid& sdf)
{
    openvdb::Vec3fGrid::Ptr normals = openvdb::tools::gradient(sdf);
    openvdb::tree::LeafManager<openvdb::Vec3fTree> normalLeaves(normals->tree());
    normalLeaves.foreach([](Vec3Leaf& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            openvdb::Vec3f n = *it;
            const float len = n.length();
            it.setValue(len > 1e-12f ? n / len : openvdb::Vec3f(0.0f));
        }
    });
    return normals;
}

} // namespace

MeanFieldSolver::MeanFieldSolver(Scene& scene, const MeanFieldParams& params) : mScene(scene), mParams(params)
{
    const double voxel = scene.voxelSize();
    checkParams(params, voxel);
    checkMemory(params, voxel, scene);
    mStencil = internal::meanFieldStencil(params, voxel);
    mReachLeaves = (internal::ballReach(params, voxel) + kLeafDim - 1) / kLeafDim;
    for (const StencilOffset& o : mStencil) mPadding = std::max({mPadding, std::abs(o.dx), std::abs(o.dy), std::abs(o.dz)});
    mPaddedOffsets = paddedOffsets(mStencil, mPadding);
    mHops = stencilHops(mStencil, mReachLeaves);
    mLambdaMax = static_cast<float>(params.thetaP + params.thetaA + params.thetaN);
    refresh();
}

MeanFieldSolver::~MeanFieldSolver() = default;

size_t MeanFieldSolver::stencilSize() const { return mStencil.size(); }

template<typename Visit>
void MeanFieldSolver::forEachNeighbourLeaf(size_t leaf, Visit&& visit) const
{
    const size_t cells = neighbourCells();
    const int32_t* neighbours = mNeighbourLeaves.data() + leaf * cells;
    for (size_t t = 0; t < cells; ++t) {
        if (neighbours[t] < 0) continue;
        const BandLeaf& b = mLeaves[neighbours[t]];
        if (b.color && b.normal) visit(static_cast<int>(t), b);
    }
}

void MeanFieldSolver::buildEdges()
{
    const float kA = static_cast<float>(1.0 / (2 * mParams.sigmaA * mParams.sigmaA));
    const float kN = static_cast<float>(1.0 / (2 * mParams.sigmaN * mParams.sigmaN));
    const float thetaP = static_cast<float>(mParams.thetaP), thetaA = static_cast<float>(mParams.thetaA),
                thetaN = static_cast<float>(mParams.thetaN);
    const size_t stencil = mStencil.size();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mLeaves.size()), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<NeighbourLeaf> table(neighbourCells());
        for (size_t i = range.begin(); i < range.end(); ++i) {
            BandLeaf& leaf = mLeaves[i];
            const LeafMask& band = leaf.q->getValueMask();
            leaf.bandCount = static_cast<int>(band.countOn());
            leaf.edges.clear();
            if (!leaf.color || !leaf.normal) continue;
            std::fill(table.begin(), table.end(), NeighbourLeaf{});
            forEachNeighbourLeaf(i, [&](int t, const BandLeaf& b) {
                table[t] = {&b.q->getValueMask(), b.color->buffer().data(), b.normal->buffer().data()};
            });
            leaf.edges.assign(size_t(leaf.bandCount) * stencil, 0);
            uint8_t* edge = leaf.edges.data();
            for (auto it = band.beginOn(); it; ++it, edge += stencil) {
                const int n = static_cast<int>(it.pos());
                const openvdb::Vec3f ci = leaf.color->getValue(n), ni = leaf.normal->getValue(n);
                const uint32_t* hop = &mHops[size_t(n) * stencil];
                for (size_t o = 0; o < stencil; ++o) {
                    const NeighbourLeaf& nb = table[hop[o] >> 16];
                    const int m = static_cast<int>(hop[o] & 0xFFFF);
                    if (!nb.band || !nb.band->isOn(m)) continue;
                    const float lambda = thetaP * mStencil[o].positionKernel + thetaA * negExp(kA * (ci - nb.color[m]).lengthSqr()) +
                                         thetaN * negExp(kN * (ni - nb.normal[m]).lengthSqr());
                    edge[o] = encodeEdge(lambda, mLambdaMax);
                }
            }
        }
    });
}

void MeanFieldSolver::refresh()
{
    if (!mScene.labelQ) {
        mScene.labelQ = openvdb::Int64Grid::create(0);
        mScene.labelQ->setName("label_q");
        mScene.labelQ->setTransform(mScene.transform());
    }
    mGeodesicPartition.reset(); // its surface graph is the geometry's, made again when next needed
    mGeodesicStale = true;      // and so is the prior made on it
    const std::vector<openvdb::CoordBBox> changed = followBand(mScene);
    mNormals = unitNormals(*mScene.sdf);
    rebuildLeaves();
    linkSegments();
    buildNeighbourTables();
    buildEdges();
    // Leaves whose band changed, and their neighbours, must be recomputed.
    for (const openvdb::CoordBBox& box : changed) markDirty(box);
}

void MeanFieldSolver::rebuildLeaves()
{
    std::unordered_map<openvdb::Coord, int32_t> oldIndex;
    oldIndex.swap(mLeafIndex);
    std::vector<BandLeaf> old;
    old.swap(mLeaves);
    for (auto it = mScene.labelQ->tree().beginLeaf(); it; ++it) {
        BandLeaf leaf;
        leaf.q = &*it;
        leaf.color = mScene.color->tree().probeConstLeaf(it->origin());
        leaf.normal = mNormals->tree().probeConstLeaf(it->origin());
        if (auto o = oldIndex.find(it->origin()); o != oldIndex.end()) {
            leaf.pending = old[o->second].pending;
            leaf.dirty = old[o->second].dirty;
        }
        mLeafIndex.emplace(it->origin(), static_cast<int32_t>(mLeaves.size()));
        mLeaves.push_back(leaf);
    }
}

void MeanFieldSolver::linkSegments()
{
    mSegments.reset();
    if (!(mParams.thetaSegment > 0)) return;
    if (!mScene.segment) mScene.segment = segmentSurface(mScene, mParams.segmentation);
    mSegments = std::make_unique<internal::SegmentSupports>(mScene.segment->tree(), mLeaves, mScene.userLabel ? &mScene.userLabel->tree() : nullptr);
}

void MeanFieldSolver::buildNeighbourTables()
{
    // The (2 reach + 1)^3 leaf positions around each leaf, looked up once: steps visit them for
    // every leaf they update.
    const size_t cells = neighbourCells();
    mNeighbourLeaves.assign(mLeaves.size() * cells, -1);
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        const openvdb::Coord origin = mLeaves[i].q->origin();
        for (size_t t = 0; t < cells; ++t) {
            const openvdb::Coord s = internal::neighbourStep(int(t), mReachLeaves);
            const openvdb::Coord o = origin.offsetBy(s.x() * kLeafDim, s.y() * kLeafDim, s.z() * kLeafDim);
            if (auto it = mLeafIndex.find(o); it != mLeafIndex.end()) mNeighbourLeaves[i * cells + t] = it->second;
        }
    });
    // And their Q buffers as a step reads them (an empty leaf where there is no band leaf with
    // colours and normals): a step then reads one contiguous table per leaf.
    mNeighbourQ.assign(mLeaves.size() * cells, internal::kEmptyLeaf.data());
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        forEachNeighbourLeaf(i, [&](int t, const BandLeaf& b) { mNeighbourQ[i * cells + size_t(t)] = b.q->buffer().data(); });
    });
}

void MeanFieldSolver::addUnarySource(std::shared_ptr<const UnarySource> source)
{
    mSources.push_back(std::move(source));
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

void MeanFieldSolver::replaceUnarySource(const UnarySource* previous, std::shared_ptr<const UnarySource> source)
{
    const auto it = std::find_if(mSources.begin(), mSources.end(), [&](const auto& s) { return s.get() == previous; });
    if (previous && it != mSources.end()) *it = std::move(source);
    else mSources.push_back(std::move(source));
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

void MeanFieldSolver::markDirty(const openvdb::CoordBBox& box)
{
    if (box.empty()) return;
    const int reach = mReachLeaves * kLeafDim;
    const openvdb::Coord lo = (box.min() - openvdb::Coord(reach)) & ~(kLeafDim - 1);
    const openvdb::Coord hi = box.max() + openvdb::Coord(reach);
    for (int x = lo.x(); x <= hi.x(); x += kLeafDim)
        for (int y = lo.y(); y <= hi.y(); y += kLeafDim)
            for (int z = lo.z(); z <= hi.z(); z += kLeafDim)
                if (auto it = mLeafIndex.find(openvdb::Coord(x, y, z)); it != mLeafIndex.end())
                    mLeaves[it->second].pending = mLeaves[it->second].dirty = true;
}

void MeanFieldSolver::forgetClasses(const std::vector<int>& classes)
{
    if (classes.empty()) return;
    std::array<bool, internal::kNumClassIds> forget{};
    for (int c : classes)
        if (c >= 0 && c < internal::kNumClassIds) forget[c] = true;
    openvdb::tree::LeafManager<openvdb::Int64Tree> qLeaves(mScene.labelQ->tree());
    qLeaves.foreach([&](QLeaf& leaf, size_t) {
        const auto record = mLeafIndex.find(leaf.origin());
        if (record == mLeafIndex.end()) return;
        bool changed = false;
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const int top = ClassDistribution::unpack(*it).top();
            if (top >= 0 && forget[top]) {
                it.setValue(0);
                changed = true;
            }
        }
        BandLeaf& band = mLeaves[size_t(record->second)];
        if (changed) band.pending = band.dirty = band.qChanged = true;
    });
    // Neighbours of forgotten voxels must be recomputed as well.
    for (size_t i = 0; i < mLeaves.size(); ++i)
        if (mLeaves[i].dirty) markDirty(mLeaves[i].q->getNodeBoundingBox());
}

bool MeanFieldSolver::vectorisedMessages() const
{
    return internal::messageKernel(mParams.vectorised, mStencil.size()) != internal::messagesPortable;
}

size_t MeanFieldSolver::bandVoxelCount() const { return mScene.labelQ->activeVoxelCount(); }

double MeanFieldSolver::edgeBytesPerVoxel() const { return static_cast<double>(mStencil.size()); }

double MeanFieldSolver::qBytesPerVoxel() const
{
    const double n = static_cast<double>(std::max<openvdb::Index64>(1, mScene.labelQ->activeVoxelCount()));
    return static_cast<double>(mScene.labelQ->memUsage()) / n;
}

MeanFieldStepStats MeanFieldSolver::step() { return run(nullptr); }
MeanFieldStepStats MeanFieldSolver::step(const openvdb::CoordBBox& region) { return run(&region); }

const GeodesicPartition& MeanFieldSolver::geodesicPartition()
{
    if (!mGeodesicPartition) mGeodesicPartition = std::make_unique<GeodesicPartition>(mScene, mParams.geodesic);
    return *mGeodesicPartition;
}

void MeanFieldSolver::refreshGeodesicPrior()
{
    mGeodesicStale = false;
    std::shared_ptr<const UnarySource> prior = geodesicUnary(geodesicPartition().labels(mScene), float(mParams.thetaGeodesic));
    // Below every other source: an enclose gesture or the forest overrides it.
    const auto it = std::find(mSources.begin(), mSources.end(), mGeodesicPrior);
    if (mGeodesicPrior && it != mSources.end()) *it = prior;
    else mSources.insert(mSources.begin(), prior);
    mGeodesicPrior = std::move(prior);
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

MeanFieldStepStats MeanFieldSolver::run(const openvdb::CoordBBox* region)
{
    if (mParams.thetaGeodesic > 0 && mGeodesicStale) refreshGeodesicPrior();
    if (mSegments) mSegments->update(mLeaves, mScene.userLabel ? &mScene.userLabel->tree() : nullptr, static_cast<float>(mParams.tolerance));
    const std::vector<int32_t> scheduled = internal::scheduledLeaves(mLeaves, region);
    if (scheduled.empty()) return {};
    const bool backwards = (mSweeps++ & 1) != 0;
    const std::vector<internal::LeafOutcome> outcomes = internal::sweep(stepInputs(), scheduled, backwards);
    return internal::finishStep(mLeaves, scheduled, outcomes, mNeighbourLeaves.data(), neighbourCells());
}

internal::StepInputs MeanFieldSolver::stepInputs() const
{
    UnaryCosts background; // eq. (5)
    background.count = 1;
    background.otherCost = static_cast<float>(mParams.thetaBackground);
    const int stencil = static_cast<int>(mStencil.size());
    const internal::VoxelUpdate update{internal::messageKernel(mParams.vectorised, mStencil.size()), mLambdaMax / (254.0f * 255.0f),
                                       static_cast<int>(mScene.classes.size())};
    return {mLeaves.data(),
            mNeighbourQ.data(),
            neighbourCells(),
            mReachLeaves,
            mPadding,
            mPaddedOffsets.data(),
            stencil,
            internal::paddedQFill(mPadding),
            update,
            &mSources,
            mScene.userLabel ? &mScene.userLabel->tree() : nullptr,
            background,
            static_cast<int>(std::ceil(mParams.confidence * 255.0)),
            mSegments.get(),
            static_cast<float>(mParams.thetaSegment)};
}

void MeanFieldSolver::writeLabels()
{
    openvdb::Int32Grid::Ptr labels = mScene.createLabelGrid("label");
    labels->tree().topologyUnion(mScene.labelQ->tree());
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(labels->tree());
    const openvdb::Int64Tree& qTree = mScene.labelQ->tree();
    leaves.foreach([&](internal::LabelLeaf& leaf, size_t) {
        const QLeaf* q = qTree.probeConstLeaf(leaf.origin());
        if (!q) return;
        for (auto it = leaf.beginValueOn(); it; ++it)
            it.setValue(std::max(0, ClassDistribution::unpack(q->getValue(it.pos())).top()));
    });
    mScene.label = labels;
}

} // namespace vdbpaint
