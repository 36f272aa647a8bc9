#include "vdbpaint/learn/ForestPrediction.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace vdbpaint {

namespace internal {

using PredictionLeaf = openvdb::Int64Tree::LeafNodeType;

/// The 4 most probable classes of @a p (@a n classes; ties: the lower id), packed.
inline int64_t packTopClasses(const float* p, int n)
{
    std::array<std::pair<float, int>, ClassDistribution::kSlots> best{};
    int count = 0;
    for (int id = 0; id < n; ++id) {
        const float v = p[id];
        if (!(v > 0.0f)) continue;
        int at = count < ClassDistribution::kSlots ? count++ : ClassDistribution::kSlots;
        if (at == ClassDistribution::kSlots) {
            if (!(v > best[ClassDistribution::kSlots - 1].first)) continue;
            at = ClassDistribution::kSlots - 1;
        }
        while (at > 0 && best[at - 1].first < v) { best[at] = best[at - 1]; --at; }
        best[at] = {v, id};
    }
    ClassDistribution d;
    int slots = 0;
    for (int s = 0; s < count; ++s) {
        const int quanta = static_cast<int>(best[s].first * 255.0f + 0.5f);
        if (quanta <= 0) break;
        d.classes[slots] = static_cast<uint8_t>(best[s].second);
        d.quanta[slots++] = static_cast<uint8_t>(std::min(quanta, 255));
    }
    return d.pack();
}

struct LeafScratch {
    std::vector<int> offsets;
    std::vector<float> rows, probabilities;
};

} // namespace internal

openvdb::Int64Grid::Ptr predictBand(const Scene& scene, const VoxelFeatures& features, const StreamingForest& forest,
                                    ForestPredictionStats* stats, const std::vector<float>& classPrior)
{
    using namespace internal;
    if (forest.schema().dimension != features.dimension())
        throw InputError(fmt::format("the forest expects {} features per voxel, the '{}' features have {}", forest.schema().dimension,
                                     features.name(), features.dimension()));
    const auto start = std::chrono::steady_clock::now();
    openvdb::Int64Grid::Ptr out = openvdb::Int64Grid::create(0);
    out->setName("forest_q");
    out->setTransform(scene.transform());
    const int classes = forest.classCount();
    if (classes == 0) return out;

    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    std::vector<std::unique_ptr<PredictionLeaf>> results(leaves.leafCount());
    tbb::enumerable_thread_specific<LeafScratch> scratchPool;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](const tbb::blocked_range<size_t>& range) {
        LeafScratch& scratch = scratchPool.local();
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const openvdb::Coord origin = leaves.leaf(i).origin();
            features.computeLeaf(origin, scratch.offsets, scratch.rows);
            if (scratch.offsets.empty()) continue;
            const size_t n = scratch.offsets.size();
            scratch.probabilities.resize(n * size_t(classes));
            forest.predict(scratch.rows.data(), n, scratch.probabilities.data());
            if (!classPrior.empty())
                for (size_t k = 0; k < n; ++k) {
                    float* p = &scratch.probabilities[k * size_t(classes)];
                    float sum = 0.0f;
                    for (int l = 0; l < classes; ++l) sum += (p[l] *= l < int(classPrior.size()) ? classPrior[size_t(l)] : 0.0f);
                    if (sum > 0.0f)
                        for (int l = 0; l < classes; ++l) p[l] /= sum;
                }
            auto leaf = std::make_unique<PredictionLeaf>(origin, int64_t(0));
            for (size_t k = 0; k < n; ++k)
                leaf->setValueOn(scratch.offsets[k], packTopClasses(&scratch.probabilities[k * size_t(classes)], classes));
            if (!leaf->isEmpty()) results[i] = std::move(leaf);
        }
    });
    size_t voxels = 0;
    for (auto& leaf : results)
        if (leaf) {
            voxels += leaf->onVoxelCount();
            out->tree().addLeaf(leaf.release());
        }
    if (stats) {
        stats->voxels = voxels;
        stats->seconds = secondsSince(start);
    }
    return out;
}

std::vector<float> temperedPrior(const std::vector<float>& shares, float power)
{
    if (!(power >= 0.0f && power <= 2.0f)) throw InputError(fmt::format("class prior power {} is outside [0, 2]", power));
    std::vector<float> prior(shares.size());
    std::transform(shares.begin(), shares.end(), prior.begin(), [power](float share) { return std::pow(share, power); });
    return prior;
}

openvdb::Int32Grid::Ptr predictionLabels(const openvdb::Int64Grid& predictions, const Scene& scene)
{
    openvdb::Int32Grid::Ptr labels = scene.createLabelGrid("forest_label");
    labels->tree().topologyUnion(predictions.tree());
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(labels->tree());
    leaves.foreach([&](openvdb::Int32Tree::LeafNodeType& leaf, size_t) {
        const auto* p = predictions.tree().probeConstLeaf(leaf.origin());
        if (!p) return;
        for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(std::max(0, ClassDistribution::unpack(p->getValue(it.pos())).top()));
    });
    return labels;
}

MeanFieldParams predictionSmoothingParams()
{
    MeanFieldParams params;
    params.radius = 0.15;
    return params;
}

ForestUnaries::ForestUnaries(openvdb::Int64Grid::ConstPtr predictions, int classCount, float weight)
    : mPredictions(std::move(predictions)), mClassCount(std::max(1, classCount)), mWeight(weight)
{
    if (!(weight > 0.0f)) throw InputError(fmt::format("the forest unary weight must be > 0 (got {})", weight));
}

void ForestUnaries::leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const
{
    const auto* leaf = mPredictions->tree().probeConstLeaf(origin);
    if (!leaf) return;
    constexpr float kFloor = 1.0f / 510.0f; // half a quantum
    for (auto it = leaf->cbeginValueOn(); it; ++it) {
        const ClassDistribution d = ClassDistribution::unpack(*it);
        UnaryCosts& u = costs[it.pos()];
        u.count = d.count();
        float listed = 0.0f;
        for (int s = 0; s < u.count; ++s) {
            u.classes[s] = d.classes[s];
            u.costs[s] = -mWeight * std::log(std::max(d.probability(s), kFloor));
            listed += d.probability(s);
        }
        const float share = std::max(0.0f, 1.0f - listed) / static_cast<float>(std::max(1, mClassCount - u.count));
        u.otherCost = -mWeight * std::log(std::max(share, kFloor));
        covered.setOn(it.pos());
    }
}

void blendPredictions(Scene& scene, const openvdb::Int64Grid& predictions, float gamma)
{
    if (!(gamma >= 0.0f && gamma <= 1.0f)) throw InputError(fmt::format("the Q blend weight gamma must be in [0, 1] (got {})", gamma));
    if (!scene.labelQ) {
        scene.labelQ = openvdb::Int64Grid::create(0);
        scene.labelQ->setName("label_q");
        scene.labelQ->setTransform(scene.transform());
    }
    const openvdb::Int32Tree* user = scene.userLabel ? &scene.userLabel->tree() : nullptr;
    openvdb::Int64Tree& qTree = scene.labelQ->tree();
    for (auto p = predictions.tree().cbeginLeaf(); p; ++p) qTree.touchLeaf(p->origin()); // serial: changes topology
    openvdb::tree::LeafManager<const openvdb::Int64Tree> leaves(predictions.tree());
    leaves.foreach([&](const openvdb::Int64Tree::LeafNodeType& p, size_t) {
        auto* q = qTree.probeLeaf(p.origin());
        const auto* userLeaf = user ? user->probeConstLeaf(p.origin()) : nullptr;
        for (auto it = p.cbeginValueOn(); it; ++it) {
            const auto n = it.pos();
            if (userLeaf && userLeaf->isValueOn(n) && userLeaf->getValue(n) > 0) continue;
            const ClassDistribution pf = ClassDistribution::unpack(*it);
            const ClassDistribution old = q->isValueOn(n) ? ClassDistribution::unpack(q->getValue(n)) : ClassDistribution{};
            if (old.count() == 0) {
                q->setValueOn(n, *it);
                continue;
            }
            std::array<float, 256> mass{};
            for (int s = 0; s < old.count(); ++s) mass[old.classes[s]] += gamma * old.probability(s);
            for (int s = 0; s < pf.count(); ++s) mass[pf.classes[s]] += (1.0f - gamma) * pf.probability(s);
            q->setValueOn(n, internal::packTopClasses(mass.data(), 256));
        }
    });
}

} // namespace vdbpaint
