#include "vdbpaint/label/GeodesicLabels.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/segment/internal/SurfaceGraph.h"

#include <fmt/format.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace vdbpaint {

namespace internal {

/// The surface graph in compressed rows: the neighbours of voxel i are target[first[i]..first[i+1]).
struct SurfaceAdjacency {
    std::vector<uint32_t> first;
    std::vector<uint32_t> target;
    std::vector<float> cost;
};

float stepCost(const SurfaceVoxel& vi, const SurfaceVoxel& vj, const openvdb::Coord& o, const GeodesicParams& p)
{
    const openvdb::Vec3f step(float(o.x()), float(o.y()), float(o.z()));
    const bool convex = (vj.normal - vi.normal).dot(step) > 0.0f;
    const float angle = std::acos(std::clamp(vi.normal.dot(vj.normal), -1.0f, 1.0f));
    const float difference = angle * (convex ? float(p.convexFactor) : 1.0f) + float(p.colourWeight) * (vi.colour - vj.colour).length();
    return float(p.lengthCost) * step.length() + std::max(0.0f, difference - float(p.tolerance));
}

SurfaceAdjacency surfaceAdjacency(const IndexTree& index, const std::vector<SurfaceVoxel>& voxels, const GeodesicParams& p)
{
    const std::vector<openvdb::Coord> offsets = surfaceNeighbourOffsets(false);
    const size_t slots = offsets.size();
    // Fixed slots per voxel, filled leaf by leaf in parallel, then packed.
    std::vector<uint32_t> target(voxels.size() * slots);
    std::vector<float> cost(voxels.size() * slots);
    std::vector<uint8_t> count(voxels.size(), 0);
    openvdb::tree::LeafManager<const IndexTree> leaves(index);
    leaves.foreach([&](const IndexLeaf& leaf, size_t) {
        openvdb::tree::ValueAccessor<const IndexTree, false> acc(index);
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const uint32_t i = uint32_t(*it);
            for (const openvdb::Coord& o : offsets) {
                int32_t j;
                if (!acc.probeValue(it.getCoord() + o, j)) continue;
                const size_t slot = i * slots + count[i]++;
                target[slot] = uint32_t(j);
                cost[slot] = stepCost(voxels[i], voxels[uint32_t(j)], o, p);
            }
        }
    });
    SurfaceAdjacency graph;
    graph.first.resize(voxels.size() + 1, 0);
    for (size_t i = 0; i < voxels.size(); ++i) graph.first[i + 1] = graph.first[i] + count[i];
    graph.target.resize(graph.first.back());
    graph.cost.resize(graph.first.back());
    for (size_t i = 0; i < voxels.size(); ++i) {
        std::copy_n(target.begin() + i * slots, count[i], graph.target.begin() + graph.first[i]);
        std::copy_n(cost.begin() + i * slots, count[i], graph.cost.begin() + graph.first[i]);
    }
    return graph;
}

/// The user label of every surface voxel (0 where none).
std::vector<int32_t> seedLabels(const Scene& scene, const IndexTree& index, size_t voxels)
{
    std::vector<int32_t> seeds(voxels, 0);
    if (!scene.userLabel) return seeds;
    openvdb::tree::LeafManager<const IndexTree> leaves(index);
    leaves.foreach([&](const IndexLeaf& leaf, size_t) {
        openvdb::tree::ValueAccessor<const openvdb::Int32Tree, false> user(scene.userLabel->tree());
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            int32_t l = 0;
            if (user.probeValue(it.getCoord(), l) && l > 0) seeds[uint32_t(*it)] = l;
        }
    });
    return seeds;
}

using DijkstraEntry = std::pair<float, uint32_t>;
using DijkstraFront = std::priority_queue<DijkstraEntry, std::vector<DijkstraEntry>, std::greater<DijkstraEntry>>;

/// Dijkstra from @a front over @a graph, lowering @a distance; where @a labels is given, every
/// voxel reached takes the label of the voxel it was reached from. Equal costs pop in voxel
/// order, so the result is deterministic. Returns the voxels settled.
size_t relax(const SurfaceAdjacency& graph, DijkstraFront& front, std::vector<float>& distance, std::vector<int32_t>* labels)
{
    size_t settled = 0;
    while (!front.empty()) {
        const auto [d, i] = front.top();
        front.pop();
        if (d > distance[i]) continue;
        ++settled;
        for (uint32_t k = graph.first[i]; k < graph.first[i + 1]; ++k) {
            const uint32_t j = graph.target[k];
            const float dj = d + graph.cost[k];
            if (dj < distance[j]) {
                distance[j] = dj;
                if (labels) (*labels)[j] = (*labels)[i];
                front.emplace(dj, j);
            }
        }
    }
    return settled;
}

/// Multi-source Dijkstra from the voxels with a label > 0 in @a labels: every voxel reached takes
/// the class of its cheapest seed. Returns the path costs (infinity where none reaches).
std::vector<float> spreadFromSeeds(const SurfaceAdjacency& graph, std::vector<int32_t>& labels, size_t* reached)
{
    DijkstraFront front;
    std::vector<float> distance(labels.size(), std::numeric_limits<float>::infinity());
    for (uint32_t i = 0; i < labels.size(); ++i)
        if (labels[i] > 0) {
            distance[i] = 0.0f;
            front.emplace(0.0f, i);
        }
    const size_t settled = relax(graph, front, distance, &labels);
    if (reached) *reached = settled;
    return distance;
}

class GeodesicUnarySource : public UnarySource {
public:
    GeodesicUnarySource(openvdb::Int32Grid::ConstPtr labels, float cost) : mLabels(std::move(labels)), mCost(cost) {}

    void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const override
    {
        const auto* leaf = mLabels->tree().probeConstLeaf(origin);
        if (!leaf) return;
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            UnaryCosts& u = costs[it.pos()];
            u.count = 1;
            u.classes[0] = static_cast<uint8_t>(*it);
            u.costs[0] = 0.0f;
            u.otherCost = mCost;
            covered.setOn(it.pos());
        }
    }

private:
    openvdb::Int32Grid::ConstPtr mLabels;
    float mCost;
};

void writeLabels(IndexTree& index, const std::vector<int32_t>& labels)
{
    openvdb::tree::LeafManager<IndexTree> leaves(index);
    leaves.foreach([&](IndexLeaf& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const int32_t l = labels[uint32_t(*it)];
            it.setValue(l);
            if (l == 0) it.setValueOff();
        }
        for (auto it = leaf.beginValueOff(); it; ++it) it.setValue(0);
    });
    openvdb::tools::pruneInactive(index);
}

} // namespace internal

void checkGeodesicParams(const GeodesicParams& p)
{
    if (!(p.lengthCost > 0) || !std::isfinite(p.lengthCost))
        throw InputError(fmt::format("geodesic length cost must be positive, got {}", p.lengthCost));
    if (!(p.tolerance >= 0) || !std::isfinite(p.tolerance))
        throw InputError(fmt::format("geodesic tolerance must be at least 0, got {}", p.tolerance));
    if (!(p.colourWeight >= 0) || !std::isfinite(p.colourWeight))
        throw InputError(fmt::format("geodesic colour weight must be at least 0, got {}", p.colourWeight));
    if (!(p.convexFactor >= 0 && p.convexFactor <= 1))
        throw InputError(fmt::format("geodesic convex factor must be in [0, 1], got {}", p.convexFactor));
    if (p.normalRadius < 0 || p.normalRadius > 4)
        throw InputError(fmt::format("geodesic normal radius must be 0 to 4 voxels, got {}", p.normalRadius));
}

GeodesicPartition::GeodesicPartition(const Scene& scene, const GeodesicParams& params)
{
    checkGeodesicParams(params);
    mIndex = scene.createLabelGrid("geodesic_label");
    mIndex->setTree(std::make_shared<internal::IndexTree>(scene.sdf->tree(), 0, openvdb::TopologyCopy()));
    const std::vector<internal::SurfaceVoxel> voxels = internal::numberSurfaceVoxels(scene, mIndex->tree(), params.normalRadius);
    mVoxels = voxels.size();
    mGraph = std::make_unique<internal::SurfaceAdjacency>(internal::surfaceAdjacency(mIndex->tree(), voxels, params));
}

GeodesicPartition::~GeodesicPartition() = default;

openvdb::Int32Grid::Ptr GeodesicPartition::labels(const Scene& scene, GeodesicStats* stats) const
{
    std::vector<int32_t> labels = internal::seedLabels(scene, mIndex->tree(), mVoxels);
    const size_t seeds = size_t(std::count_if(labels.begin(), labels.end(), [](int32_t l) { return l > 0; }));
    size_t reached = 0;
    internal::spreadFromSeeds(*mGraph, labels, &reached);
    openvdb::Int32Grid::Ptr grid = mIndex->deepCopy();
    internal::writeLabels(grid->tree(), labels);
    if (stats) *stats = {mVoxels, seeds, reached};
    return grid;
}

std::vector<float> GeodesicPartition::distances(const Scene& scene) const
{
    std::vector<int32_t> labels = internal::seedLabels(scene, mIndex->tree(), mVoxels);
    return internal::spreadFromSeeds(*mGraph, labels, nullptr);
}

void GeodesicPartition::addSeeds(std::vector<float>& distances, const std::vector<uint32_t>& seeds) const
{
    if (distances.size() != mVoxels)
        throw InputError(fmt::format("geodesic distances for {} voxels, but the surface has {}", distances.size(), mVoxels));
    internal::DijkstraFront front;
    for (const uint32_t i : seeds) {
        if (i >= mVoxels) throw InputError(fmt::format("surface voxel {} does not exist ({} voxels)", i, mVoxels));
        distances[i] = 0.0f;
        front.emplace(0.0f, i);
    }
    internal::relax(*mGraph, front, distances, nullptr);
}

openvdb::Int32Grid::Ptr geodesicLabels(const Scene& scene, const GeodesicParams& params, GeodesicStats* stats)
{
    return GeodesicPartition(scene, params).labels(scene, stats);
}

std::shared_ptr<const UnarySource> geodesicUnary(openvdb::Int32Grid::ConstPtr labels, float cost)
{
    return std::make_shared<internal::GeodesicUnarySource>(std::move(labels), cost);
}

} // namespace vdbpaint
