#include "vdbpaint/segment/SurfaceSegmentation.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/SdfGradient.h"

#include <fmt/format.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_sort.h>

#include <cmath>
#include <numeric>
#include <vector>

namespace vdbpaint {

namespace internal {

using IndexTree = openvdb::Int32Tree;
using IndexLeaf = IndexTree::LeafNodeType;

struct SurfaceVoxel {
    openvdb::Vec3f normal; ///< unit, or 0 where the gradient vanishes
    openvdb::Vec3f colour;
};

struct GraphEdge {
    float weight;
    uint32_t a, b; ///< surface-voxel indices, a < b
    bool operator<(const GraphEdge& o) const { return weight != o.weight ? weight < o.weight : a != o.a ? a < o.a : b < o.b; }
};

/// The 9 of the 18 face and edge neighbour offsets that come after the voxel (each edge is made
/// once; the 8 corner neighbours would add 40 % more edges to sort).
std::vector<openvdb::Coord> forwardOffsets()
{
    std::vector<openvdb::Coord> offsets;
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz)
                if (openvdb::Coord(0) < openvdb::Coord(dx, dy, dz) && std::abs(dx) + std::abs(dy) + std::abs(dz) <= 2) offsets.emplace_back(dx, dy, dz);
    return offsets;
}

/// The surface voxels of @a scene, numbered in tree order: their index in @a index (the sdf's
/// topology, -1 and inactive elsewhere), their normals and colours in the result.
std::vector<SurfaceVoxel> numberSurfaceVoxels(const Scene& scene, IndexTree& index)
{
    const float surface = static_cast<float>(scene.voxelSize());
    const openvdb::FloatTree& sdf = scene.sdf->tree();
    openvdb::tree::LeafManager<IndexTree> leaves(index);
    std::vector<uint32_t> first(leaves.leafCount() + 1, 0);
    leaves.foreach([&](IndexLeaf& leaf, size_t n) {
        const auto* s = sdf.probeConstLeaf(leaf.origin());
        uint32_t count = 0;
        for (auto it = leaf.beginValueAll(); it; ++it) {
            const bool on = s && s->isValueOn(it.pos()) && std::abs(s->getValue(it.pos())) <= surface;
            it.setValueOn(on);
            count += on;
        }
        first[n + 1] = count;
    });
    std::partial_sum(first.begin(), first.end(), first.begin());
    std::vector<SurfaceVoxel> voxels(first.back());
    leaves.foreach([&](IndexLeaf& leaf, size_t n) {
        const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
        const auto* colour = scene.color ? scene.color->tree().probeConstLeaf(leaf.origin()) : nullptr;
        uint32_t i = first[n];
        for (auto it = leaf.beginValueOn(); it; ++it, ++i) {
            it.setValue(static_cast<int32_t>(i));
            const openvdb::Vec3f g = bandSdfGradient(acc, it.getCoord(), acc.getValue(it.getCoord()));
            const float length = g.length();
            voxels[i].normal = length > 0 ? g / length : openvdb::Vec3f(0.0f);
            voxels[i].colour = colour ? colour->getValue(it.pos()) : openvdb::Vec3f(0.0f);
        }
    });
    return voxels;
}

/// Every edge of the surface graph, sorted by weight (then by ends: a deterministic order).
std::vector<GraphEdge> surfaceEdges(const IndexTree& index, const std::vector<SurfaceVoxel>& voxels, const SegmentationParams& p)
{
    const std::vector<openvdb::Coord> offsets = forwardOffsets();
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
                const openvdb::Vec3f step(float(o.x()), float(o.y()), float(o.z()));
                const bool convex = (vj.normal - vi.normal).dot(step) > 0.0f;
                const float bend = std::max(0.0f, 1.0f - vi.normal.dot(vj.normal)) * (convex ? float(p.convexFactor) : 1.0f);
                perLeaf[n].push_back({bend + float(p.colourWeight) * (vi.colour - vj.colour).length(), uint32_t(*it), uint32_t(j)});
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
