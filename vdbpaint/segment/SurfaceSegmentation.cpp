#include "vdbpaint/segment/SurfaceSegmentation.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/segment/internal/SurfaceGraph.h"

#include <fmt/format.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_sort.h>

#include <cmath>
#include <numeric>
#include <vector>

namespace vdbpaint {

namespace internal {

struct GraphEdge {
    float weight;
    uint32_t a, b; ///< surface-voxel indices, a < b
    bool operator<(const GraphEdge& o) const { return weight != o.weight ? weight < o.weight : a != o.a ? a < o.a : b < o.b; }
};

/// Every edge of the surface graph, sorted by weight (then by ends: a deterministic order).
std::vector<GraphEdge> surfaceEdges(const IndexTree& index, const std::vector<SurfaceVoxel>& voxels, const SegmentationParams& p)
{
    const std::vector<openvdb::Coord> offsets = surfaceNeighbourOffsets(true);
    const CreaseColourDifference difference{float(p.colourWeight), float(p.convexFactor)};
    openvdb::tree::LeafManager<const IndexTree> leaves(index);
    std::vector<std::vector<GraphEdge>> perLeaf(leaves.leafCount());
    leaves.foreach([&](const IndexLeaf& leaf, size_t n) {
        openvdb::tree::ValueAccessor<const IndexTree, false> acc(index);
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const SurfaceVoxel& vi = voxels[uint32_t(*it)];
            for (const openvdb::Coord& o : offsets) {
                int32_t j;
                if (!acc.probeValue(it.getCoord() + o, j)) continue;
                const SurfaceVoxel& vj = voxels[uint32_t(j)];
                perLeaf[n].push_back({difference(vi, vj, o), uint32_t(*it), uint32_t(j)});
            }
        }
    });
    std::vector<GraphEdge> edges;
    for (const auto& part : perLeaf) edges.insert(edges.end(), part.begin(), part.end());
    tbb::parallel_sort(edges.begin(), edges.end());
    return edges;
}

/// Union-find over the surface voxels with the component sizes and internal differences of the
/// Felzenszwalb-Huttenlocher predicate.
class Components {
public:
    explicit Components(size_t n) : mParent(n), mSize(n, 1), mInternal(n, 0.0f) { std::iota(mParent.begin(), mParent.end(), 0u); }

    uint32_t find(uint32_t x)
    {
        while (mParent[x] != x) x = mParent[x] = mParent[mParent[x]]; // path halving
        return x;
    }
    uint32_t size(uint32_t root) const { return mSize[root]; }
    /// Internal difference plus k / size: the largest edge weight that may join the component.
    float tolerance(uint32_t root, float k) const { return mInternal[root] + k / float(mSize[root]); }
    void join(uint32_t a, uint32_t b, float weight)
    {
        if (mSize[a] < mSize[b]) std::swap(a, b);
        mParent[b] = a;
        mSize[a] += mSize[b];
        mInternal[a] = std::max({mInternal[a], mInternal[b], weight});
    }

private:
    std::vector<uint32_t> mParent, mSize;
    std::vector<float> mInternal;
};

/// Each voxel's component: the predicate's merges, then components below @a minVoxels merged
/// along their cheapest edges.
Components segmentGraph(size_t voxels, const std::vector<GraphEdge>& edges, const SegmentationParams& p)
{
    Components c(voxels);
    const float k = static_cast<float>(p.threshold);
    for (const GraphEdge& e : edges) {
        const uint32_t a = c.find(e.a), b = c.find(e.b);
        if (a != b && e.weight <= c.tolerance(a, k) && e.weight <= c.tolerance(b, k)) c.join(a, b, e.weight);
    }
    for (const GraphEdge& e : edges) {
        const uint32_t a = c.find(e.a), b = c.find(e.b);
        if (a != b && (c.size(a) < uint32_t(p.minVoxels) || c.size(b) < uint32_t(p.minVoxels))) c.join(a, b, e.weight);
    }
    return c;
}

/// Segment ids 1.. by the first voxel of each component; writes them over the indices in @a index.
size_t writeSegmentIds(IndexTree& index, Components& components, size_t voxels)
{
    std::vector<int32_t> idOfRoot(voxels, 0);
    int32_t next = 0;
    for (uint32_t i = 0; i < voxels; ++i) {
        int32_t& id = idOfRoot[components.find(i)];
        if (id == 0) id = ++next;
    }
    openvdb::tree::LeafManager<IndexTree> leaves(index);
    leaves.foreach([&](IndexLeaf& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(idOfRoot[components.find(uint32_t(*it))]);
        for (auto it = leaf.beginValueOff(); it; ++it) it.setValue(0);
    });
    return size_t(next);
}

} // namespace internal

openvdb::Int32Grid::Ptr segmentSurface(const Scene& scene, const SegmentationParams& params, SegmentationStats* stats)
{
    if (!(params.threshold > 0) || !std::isfinite(params.threshold))
        throw InputError(fmt::format("segmentation threshold must be positive, got {}", params.threshold));
    if (!(params.colourWeight >= 0) || !std::isfinite(params.colourWeight))
        throw InputError(fmt::format("segmentation colour weight must be at least 0, got {}", params.colourWeight));
    if (!(params.convexFactor >= 0 && params.convexFactor <= 1))
        throw InputError(fmt::format("convex factor must be in [0, 1], got {}", params.convexFactor));
    if (params.minVoxels < 1) throw InputError(fmt::format("minimum segment size must be at least 1 voxel, got {}", params.minVoxels));

    openvdb::Int32Grid::Ptr grid = scene.createLabelGrid("segment");
    grid->setTree(std::make_shared<internal::IndexTree>(scene.sdf->tree(), 0, openvdb::TopologyCopy()));
    const std::vector<internal::SurfaceVoxel> voxels = internal::numberSurfaceVoxels(scene, grid->tree());
    const std::vector<internal::GraphEdge> edges = internal::surfaceEdges(grid->tree(), voxels, params);
    internal::Components components = internal::segmentGraph(voxels.size(), edges, params);
    const size_t segments = internal::writeSegmentIds(grid->tree(), components, voxels.size());
    openvdb::tools::pruneInactive(grid->tree());
    if (stats) *stats = {voxels.size(), edges.size(), segments};
    return grid;
}

} // namespace vdbpaint
