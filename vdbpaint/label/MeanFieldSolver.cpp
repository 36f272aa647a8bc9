#include "vdbpaint/label/MeanFieldSolver.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/ClassDistribution.h"

#include <fmt/format.h>
#include <openvdb/tools/GridOperators.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

namespace vdbpaint {

using QLeaf = openvdb::Int64Tree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3fTree::LeafNodeType;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using LabelLeaf = openvdb::Int32Tree::LeafNodeType;

struct MeanFieldSolver::BandLeaf {
    QLeaf* q = nullptr;
    const Vec3Leaf* color = nullptr;
    const Vec3Leaf* normal = nullptr;
    bool pending = true; ///< its inputs changed since it was last computed
    bool dirty = true;   ///< edited or new: no confidence skipping
};

namespace internal {

constexpr int kLeafDim = 8;
constexpr int kLeafVoxels = kLeafDim * kLeafDim * kLeafDim;
constexpr int kNumClassIds = ClassTable::kMaxId + 1;

inline int leafOffset(int x, int y, int z) { return (x << 6) | (y << 3) | z; }

/// The largest change, in quanta, of any class's probability between two distributions.
inline int largestChange(const ClassDistribution& a, const ClassDistribution& b)
{
    const auto quantaOf = [](const ClassDistribution& d, uint8_t id) {
        for (int s = 0; s < ClassDistribution::kSlots && d.quanta[s]; ++s)
            if (d.classes[s] == id) return int(d.quanta[s]);
        return 0;
    };
    int largest = 0;
    for (int s = 0; s < ClassDistribution::kSlots; ++s) {
        if (a.quanta[s]) largest = std::max(largest, std::abs(a.quanta[s] - quantaOf(b, a.classes[s])));
        if (b.quanta[s]) largest = std::max(largest, std::abs(b.quanta[s] - quantaOf(a, b.classes[s])));
    }
    return largest;
}

/// The class-id bytes of a packed ClassDistribution.
constexpr uint64_t kClassBytes = 0x00FF00FF00FF00FFull;

/// exp(-x) for x >= 0 from a table (step 1/128, 0 beyond 16): the kernels are evaluated for every
/// neighbour, and std::exp was half of the update's time.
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

/// What a voxel's update reads of one neighbouring leaf.
struct NeighbourLeaf {
    const int64_t* q = nullptr; ///< null: no band leaf there
    const LeafMask* band = nullptr;
    const openvdb::Vec3f* color = nullptr;
    const openvdb::Vec3f* normal = nullptr;
};

struct Candidate {
    float first;    ///< energy: message - unary cost
    uint8_t second; ///< class id
};

/// Per-thread scratch: a dense accumulator over class ids and the list of ids it touched.
struct Scratch {
    std::array<float, kNumClassIds> message{};
    std::array<bool, kNumClassIds> isTouched{};
    std::array<uint8_t, kNumClassIds> touched{};
    std::array<UnaryCosts, kLeafVoxels> unary{};
    std::array<Candidate, kNumClassIds> energy;
};

} // namespace internal

MeanFieldSolver::MeanFieldSolver(Scene& scene, const MeanFieldParams& params) : mScene(scene), mParams(params)
{
    const double voxel = scene.voxelSize();
    if (!(params.radius >= voxel)) throw InputError(fmt::format("mean-field radius {} m is below the voxel size {} m", params.radius, voxel));
    if (!(params.sigmaP > 0 && params.sigmaA > 0 && params.sigmaN > 0)) throw InputError("mean-field kernel widths must be positive");
    if (!(params.thetaP >= 0 && params.thetaA >= 0 && params.thetaN >= 0 && params.thetaBackground >= 0))
        throw InputError("mean-field weights must be >= 0");
    if (params.fastStencilSize < 6) throw InputError("fast stencil size must be >= 6");

    const int reach = static_cast<int>(std::floor(params.radius / voxel));
    for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
            for (int k = -reach; k <= reach; ++k) {
                const double d2 = double(i * i + j * j + k * k) * voxel * voxel;
                if ((i | j | k) == 0 || d2 > params.radius * params.radius) continue;
                mStencil.push_back({i, j, k, static_cast<float>(std::exp(-d2 / (2 * params.sigmaP * params.sigmaP)))});
            }
    if (params.method == MeanFieldMethod::Fast && mStencil.size() > size_t(params.fastStencilSize)) {
        // The 6 face neighbours (they connect every voxel to every other; a regular sub-lattice
        // would split the band into independent sub-grids) and a fixed pseudo-random sample of
        // the rest of the ball, so the average over the sample estimates the full one.
        std::vector<Offset> faces, rest;
        for (const Offset& o : mStencil) {
            if (std::abs(o.dx) + std::abs(o.dy) + std::abs(o.dz) == 1) faces.push_back(o);
            else if (std::make_tuple(o.dx, o.dy, o.dz) > std::make_tuple(0, 0, 0)) rest.push_back(o); // one of each +-pair
        }
        // Ordered by a hash of the offset: the same sample with any standard library.
        const auto hash = [](const Offset& o) {
            uint64_t h = (uint64_t(uint32_t(o.dx)) * 73856093u) ^ (uint64_t(uint32_t(o.dy)) * 19349663u) ^ (uint64_t(uint32_t(o.dz)) * 83492791u);
            h ^= h >> 33;
            h *= 0xff51afd7ed558ccdull;
            return h ^ (h >> 33);
        };
        std::sort(rest.begin(), rest.end(), [&](const Offset& a, const Offset& b) { return hash(a) < hash(b); });
        rest.resize(std::min(rest.size(), (size_t(params.fastStencilSize) - faces.size()) / 2));
        // Symmetric (o and -o): a one-sided sample would let labels spread faster one way, and
        // move the boundaries where two classes compete.
        for (size_t i = 0, n = rest.size(); i < n; ++i) rest.push_back({-rest[i].dx, -rest[i].dy, -rest[i].dz, rest[i].positionKernel});
        mStencil = faces;
        mStencil.insert(mStencil.end(), rest.begin(), rest.end());
    }
    if (mStencil.empty()) throw InputError("mean-field radius gives an empty neighbourhood");
    mReachLeaves = (reach + internal::kLeafDim - 1) / internal::kLeafDim;
    refresh();
}

MeanFieldSolver::~MeanFieldSolver() = default;

void MeanFieldSolver::refresh()
{
    Scene& scene = mScene;
    const float trunc = static_cast<float>(scene.truncation());
    if (!scene.labelQ) {
        scene.labelQ = openvdb::Int64Grid::create(0);
        scene.labelQ->setName("label_q");
        scene.labelQ->setTransform(scene.transform());
    }
    openvdb::Int64Tree& qTree = scene.labelQ->tree();

    // Band masks of the sdf leaves, in parallel.
    openvdb::tree::LeafManager<const openvdb::FloatTree> sdfLeaves(scene.sdf->tree());
    std::vector<LeafMask> bandMasks(sdfLeaves.leafCount());
    sdfLeaves.foreach([&](const FloatLeaf& leaf, size_t i) {
        LeafMask m;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (std::abs(*it) < trunc) m.setOn(it.pos());
        bandMasks[i] = m;
    });
    // Topology of Q follows the band: new voxels start empty (their first step sets them from the
    // unary), voxels that left the band are switched off.
    // Boxes, not leaf pointers: pruneInactive below deletes leaves that emptied.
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

    // Normals from the sdf gradient (OpenVDB's leaf-parallel operator), unit length.
    mNormals = openvdb::tools::gradient(*scene.sdf);
    openvdb::tree::LeafManager<openvdb::Vec3fTree> normalLeaves(mNormals->tree());
    normalLeaves.foreach([](Vec3Leaf& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            openvdb::Vec3f n = *it;
            const float len = n.length();
            it.setValue(len > 1e-12f ? n / len : openvdb::Vec3f(0.0f));
        }
    });

    // Leaf table; leaves whose band changed, and their neighbours, must be recomputed.
    std::unordered_map<openvdb::Coord, int32_t> oldIndex;
    oldIndex.swap(mLeafIndex);
    std::vector<BandLeaf> old;
    old.swap(mLeaves);
    for (auto it = qTree.beginLeaf(); it; ++it) {
        BandLeaf leaf;
        leaf.q = &*it;
        leaf.color = scene.color->tree().probeConstLeaf(it->origin());
        leaf.normal = mNormals->tree().probeConstLeaf(it->origin());
        if (auto o = oldIndex.find(it->origin()); o != oldIndex.end()) {
            leaf.pending = old[o->second].pending;
            leaf.dirty = old[o->second].dirty;
        }
        mLeafIndex.emplace(it->origin(), static_cast<int32_t>(mLeaves.size()));
        mLeaves.push_back(leaf);
    }
    for (const openvdb::CoordBBox& box : changed) markDirty(box);
}

void MeanFieldSolver::addUnarySource(std::shared_ptr<const UnarySource> source)
{
    mSources.push_back(std::move(source));
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

void MeanFieldSolver::markDirty(const openvdb::CoordBBox& box)
{
    if (box.empty()) return;
    const int reach = mReachLeaves * internal::kLeafDim;
    const openvdb::Coord lo = (box.min() - openvdb::Coord(reach)) & ~(internal::kLeafDim - 1);
    const openvdb::Coord hi = box.max() + openvdb::Coord(reach);
    for (int x = lo.x(); x <= hi.x(); x += internal::kLeafDim)
        for (int y = lo.y(); y <= hi.y(); y += internal::kLeafDim)
            for (int z = lo.z(); z <= hi.z(); z += internal::kLeafDim)
                if (auto it = mLeafIndex.find(openvdb::Coord(x, y, z)); it != mLeafIndex.end())
                    mLeaves[it->second].pending = mLeaves[it->second].dirty = true;
}

void MeanFieldSolver::forgetClasses(const std::vector<int>& classes)
{
    if (classes.empty()) return;
    std::array<bool, internal::kNumClassIds> forget{};
    for (int c : classes)
        if (c >= 0 && c < internal::kNumClassIds) forget[c] = true;
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        BandLeaf& leaf = mLeaves[i];
        int64_t* q = leaf.q->buffer().data();
        bool changed = false;
        for (auto it = leaf.q->getValueMask().beginOn(); it; ++it) {
            const int top = ClassDistribution::unpack(q[it.pos()]).top();
            if (top >= 0 && forget[top]) {
                q[it.pos()] = 0;
                changed = true;
            }
        }
        if (changed) leaf.pending = leaf.dirty = true;
    });
    // Neighbours of forgotten voxels must be recomputed as well.
    for (size_t i = 0; i < mLeaves.size(); ++i)
        if (mLeaves[i].dirty) markDirty(mLeaves[i].q->getNodeBoundingBox());
}

size_t MeanFieldSolver::bandVoxelCount() const { return mScene.labelQ->activeVoxelCount(); }

double MeanFieldSolver::qBytesPerVoxel() const
{
    const double n = static_cast<double>(std::max<openvdb::Index64>(1, mScene.labelQ->activeVoxelCount()));
    return static_cast<double>(mScene.labelQ->memUsage()) / n;
}

MeanFieldStepStats MeanFieldSolver::step() { return run(nullptr); }
MeanFieldStepStats MeanFieldSolver::step(const openvdb::CoordBBox& region) { return run(&region); }

MeanFieldStepStats MeanFieldSolver::run(const openvdb::CoordBBox* region)
{
    using namespace internal;
    MeanFieldStepStats stats;
    std::vector<int32_t> scheduled;
    for (size_t i = 0; i < mLeaves.size(); ++i) {
        if (!mLeaves[i].pending) continue;
        if (region && !region->hasOverlap(mLeaves[i].q->getNodeBoundingBox())) continue;
        scheduled.push_back(static_cast<int32_t>(i));
    }
    stats.leavesVisited = scheduled.size();
    if (scheduled.empty()) return stats;

    const int width = 2 * mReachLeaves + 1;
    const float kA = static_cast<float>(1.0 / (2 * mParams.sigmaA * mParams.sigmaA));
    const float kN = static_cast<float>(1.0 / (2 * mParams.sigmaN * mParams.sigmaN));
    const float thetaP = static_cast<float>(mParams.thetaP), thetaA = static_cast<float>(mParams.thetaA),
                thetaN = static_cast<float>(mParams.thetaN);
    const float thetaBg = static_cast<float>(mParams.thetaBackground);
    const int numClasses = static_cast<int>(mScene.classes.size());
    const int quantumConfident = static_cast<int>(std::ceil(mParams.confidence * 255.0));
    const openvdb::Int32Tree* userTree = mScene.userLabel ? &mScene.userLabel->tree() : nullptr;

    std::vector<uint8_t> leafChanged(scheduled.size(), 0);
    std::vector<size_t> leafUpdated(scheduled.size(), 0), leafLabelChanges(scheduled.size(), 0);
    std::vector<int> leafMaxChange(scheduled.size(), 0);
    tbb::enumerable_thread_specific<Scratch> scratchPool;

    // Gauss-Seidel by leaf colour: leaves whose coordinates agree modulo (reach + 1) cannot see
    // each other, so each colour's leaves are updated in place, in parallel, without races and in
    // a fixed order (deterministic); voxels within a leaf are swept in place too, alternately
    // forwards and backwards. Labels then travel across a leaf per sweep instead of one radius
    // per Jacobi iteration.
    const int period = mReachLeaves + 1;
    std::vector<std::vector<size_t>> phases(size_t(period) * period * period);
    for (size_t s = 0; s < scheduled.size(); ++s) {
        const openvdb::Coord o = mLeaves[scheduled[s]].q->origin();
        const auto mod = [&](int v) { return ((v >> 3) % period + period) % period; };
        phases[(mod(o.x()) * period + mod(o.y())) * period + mod(o.z())].push_back(s);
    }
    const bool backwards = (mSweeps++ & 1) != 0;
    const auto updateLeaves = [&](const std::vector<size_t>& phase, const tbb::blocked_range<size_t>& range) {
        Scratch& scratch = scratchPool.local();
        std::vector<NeighbourLeaf> table(size_t(width) * width * width);
        for (size_t r = range.begin(); r < range.end(); ++r) {
            const size_t s = phase[r];
            const BandLeaf& leaf = mLeaves[scheduled[s]];
            const openvdb::Coord origin = leaf.q->origin();
            for (int i = 0; i < width; ++i)
                for (int j = 0; j < width; ++j)
                    for (int k = 0; k < width; ++k) {
                        const openvdb::Coord o = origin + openvdb::Coord((i - mReachLeaves) * kLeafDim, (j - mReachLeaves) * kLeafDim, (k - mReachLeaves) * kLeafDim);
                        NeighbourLeaf& n = table[(i * width + j) * width + k];
                        n = NeighbourLeaf{};
                        auto it = mLeafIndex.find(o);
                        if (it == mLeafIndex.end()) continue;
                        const BandLeaf& b = mLeaves[it->second];
                        if (!b.color || !b.normal) continue;
                        n.q = b.q->buffer().data();
                        n.band = &b.q->getValueMask();
                        n.color = b.color->buffer().data();
                        n.normal = b.normal->buffer().data();
                    }
            const NeighbourLeaf& self = table[(mReachLeaves * width + mReachLeaves) * width + mReachLeaves];

            // Unaries: eq. (5) everywhere, then the sources in order.
            LeafMask covered;
            for (UnaryCosts& u : scratch.unary) {
                u.count = 1;
                u.classes[0] = 0;
                u.costs[0] = 0.0f;
                u.otherCost = thetaBg;
            }
            for (const auto& source : mSources) source->leafUnaries(origin, scratch.unary.data(), covered);
            const LabelLeaf* user = userTree ? userTree->probeConstLeaf(origin) : nullptr;

            int64_t* const q = leaf.q->buffer().data();
            const LeafMask& band = leaf.q->getValueMask();
            size_t updated = 0, labelChanges = 0;
            int maxChange = 0;
            bool changed = false;
            for (int step = 0; step < kLeafVoxels; ++step) {
                const int n = backwards ? kLeafVoxels - 1 - step : step;
                if (!band.isOn(n)) continue;
                const ClassDistribution before = ClassDistribution::unpack(q[n]);
                int64_t result;
                if (user && user->isValueOn(n) && user->getValue(n) > 0) {
                    result = ClassDistribution::certain(user->getValue(n)); // eq. (6): clamped
                } else if (!leaf.dirty && before.quanta[0] >= quantumConfident) {
                    continue; // adaptive scheduling: confident voxels are left alone
                } else if (!self.q) {
                    continue;
                } else {
                    ++updated;
                    const int x = n >> 6, y = (n >> 3) & 7, z = n & 7;
                    const openvdb::Vec3f ci = self.color[n], ni = self.normal[n];
                    int touchedCount = 0, inBand = 0;
                    for (const Offset& o : mStencil) {
                        const int nx = x + o.dx, ny = y + o.dy, nz = z + o.dz;
                        const NeighbourLeaf& nb = table[(((nx >> 3) + mReachLeaves) * width + (ny >> 3) + mReachLeaves) * width +
                                                        (nz >> 3) + mReachLeaves];
                        if (!nb.q) continue;
                        const int m = leafOffset(nx & 7, ny & 7, nz & 7);
                        if (!nb.band->isOn(m)) continue;
                        ++inBand;
                        const int64_t packed = nb.q[m];
                        // Empty or background-only neighbours carry no pairwise support.
                        if ((static_cast<uint64_t>(packed) & kClassBytes) == 0) continue;
                        const float lambda = thetaP * o.positionKernel + thetaA * negExp(kA * (ci - nb.color[m]).lengthSqr()) +
                                             thetaN * negExp(kN * (ni - nb.normal[m]).lengthSqr());
                        const ClassDistribution q = ClassDistribution::unpack(packed);
                        for (int slot = 0; slot < ClassDistribution::kSlots && q.quanta[slot]; ++slot) {
                            const uint8_t id = q.classes[slot];
                            if (id == 0) continue; // background gives no pairwise support (see header)
                            if (!scratch.isTouched[id]) {
                                scratch.isTouched[id] = true;
                                scratch.touched[touchedCount++] = id;
                            }
                            scratch.message[id] += lambda * q.probability(slot);
                        }
                    }
                    // Candidates: classes with a message, and the classes the unary lists.
                    const UnaryCosts& u = scratch.unary[n];
                    for (int c = 0; c < u.count; ++c)
                        if (!scratch.isTouched[u.classes[c]]) {
                            scratch.isTouched[u.classes[c]] = true;
                            scratch.touched[touchedCount++] = u.classes[c];
                        }
                    const float invN = 1.0f / static_cast<float>(std::max(inBand, 1));
                    Candidate* const energy = scratch.energy.data();
                    for (int c = 0; c < touchedCount; ++c) {
                        const uint8_t id = scratch.touched[c];
                        float cost = u.otherCost;
                        for (int k = 0; k < u.count; ++k)
                            if (u.classes[k] == id) cost = u.costs[k];
                        energy[c] = {scratch.message[id] * invN - cost, id};
                        scratch.message[id] = 0.0f;
                        scratch.isTouched[id] = false;
                    }
                    // Z over every class of the table: the unlisted ones sit at -otherCost.
                    const int top = std::min(touchedCount, ClassDistribution::kSlots);
                    std::partial_sort(energy, energy + top, energy + touchedCount,
                                      [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
                    const float best = touchedCount ? std::max(energy[0].first, -u.otherCost) : -u.otherCost;
                    float sum = static_cast<float>(std::max(0, numClasses - touchedCount)) * std::exp(-u.otherCost - best);
                    for (int c = 0; c < touchedCount; ++c) sum += std::exp(energy[c].first - best);
                    ClassDistribution d;
                    int slots = 0;
                    for (int c = 0; c < top; ++c) {
                        if (!(energy[c].first > -u.otherCost)) break; // no better than an unlisted class
                        const int quanta = static_cast<int>(255.0f * std::exp(energy[c].first - best) / sum + 0.5f);
                        if (quanta <= 0) break;
                        d.classes[slots] = energy[c].second;
                        d.quanta[slots++] = static_cast<uint8_t>(std::min(quanta, 255));
                    }
                    result = d.pack();
                }
                if (result != q[n]) {
                    changed = true;
                    q[n] = result;
                    const ClassDistribution after = ClassDistribution::unpack(result);
                    if (after.top() != before.top()) ++labelChanges;
                    maxChange = std::max(maxChange, largestChange(before, after));
                }
            }
            leafChanged[s] = changed;
            leafUpdated[s] = updated;
            leafLabelChanges[s] = labelChanges;
            leafMaxChange[s] = maxChange;
        }
    };
    for (const std::vector<size_t>& phase : phases)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, phase.size()),
                          [&](const tbb::blocked_range<size_t>& range) { updateLeaves(phase, range); });

    // A leaf that changed makes its neighbourhood pending.
    for (size_t s = 0; s < scheduled.size(); ++s) {
        BandLeaf& leaf = mLeaves[scheduled[s]];
        leaf.pending = leaf.dirty = false;
        stats.voxelsUpdated += leafUpdated[s];
        stats.changedLabels += leafLabelChanges[s];
        stats.largestChange = std::max(stats.largestChange, leafMaxChange[s] / 255.0f);
    }
    for (size_t s = 0; s < scheduled.size(); ++s) {
        if (!leafChanged[s]) continue;
        const openvdb::Coord origin = mLeaves[scheduled[s]].q->origin();
        for (int i = -mReachLeaves; i <= mReachLeaves; ++i)
            for (int j = -mReachLeaves; j <= mReachLeaves; ++j)
                for (int k = -mReachLeaves; k <= mReachLeaves; ++k)
                    if (auto it = mLeafIndex.find(origin + openvdb::Coord(i * kLeafDim, j * kLeafDim, k * kLeafDim)); it != mLeafIndex.end())
                        mLeaves[it->second].pending = true;
    }
    return stats;
}

void MeanFieldSolver::writeLabels()
{
    openvdb::Int32Grid::Ptr labels = mScene.createLabelGrid("label");
    labels->tree().topologyUnion(mScene.labelQ->tree());
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(labels->tree());
    const openvdb::Int64Tree& qTree = mScene.labelQ->tree();
    leaves.foreach([&](LabelLeaf& leaf, size_t) {
        const QLeaf* q = qTree.probeConstLeaf(leaf.origin());
        if (!q) return;
        for (auto it = leaf.beginValueOn(); it; ++it)
            it.setValue(std::max(0, ClassDistribution::unpack(q->getValue(it.pos())).top()));
    });
    mScene.label = labels;
}

} // namespace vdbpaint
