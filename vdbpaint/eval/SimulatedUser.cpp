#include "vdbpaint/eval/SimulatedUser.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/eval/internal/UniformBelow.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace vdbpaint {

namespace {

struct InstanceVoxel {
    int32_t instance;
    openvdb::Coord ijk;
    int32_t label; ///< gt_label, 0 where there is none
};

/// The voxels of every instance (gt_instance != 0), sorted by instance, then coordinate.
std::vector<InstanceVoxel> instanceVoxels(const openvdb::Int32Grid& instances, const openvdb::Int32Grid& labels)
{
    // Active tiles become voxels, so every instance voxel is in a leaf.
    openvdb::Int32Grid::Ptr copy;
    if (instances.tree().activeTileCount() > 0) {
        copy = instances.deepCopy();
        copy->tree().voxelizeActiveTiles();
    }
    openvdb::tree::LeafManager<const openvdb::Int32Tree> leaves((copy ? *copy : instances).tree());
    tbb::enumerable_thread_specific<std::vector<InstanceVoxel>> local;
    leaves.foreach([&](const openvdb::Int32Tree::LeafNodeType& leaf, size_t) {
        std::vector<InstanceVoxel>& out = local.local();
        // Unregistered (IsSafe = false): cheap per leaf, and the label tree does not change.
        openvdb::tree::ValueAccessor<const openvdb::Int32Tree, false> label(labels.tree());
        const auto* gt = label.probeConstLeaf(leaf.origin());
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            if (*it == 0) continue;
            int32_t l = 0;
            if (gt) l = gt->isValueOn(it.pos()) ? gt->getValue(it.pos()) : 0;
            else if (!label.probeValue(it.getCoord(), l)) l = 0; // no leaf: an active tile, or no label
            out.push_back({*it, it.getCoord(), l});
        }
    });
    std::vector<InstanceVoxel> all;
    for (const auto& part : local) all.insert(all.end(), part.begin(), part.end());
    // Keys are unique, so the order (and what follows) does not depend on the thread count.
    tbb::parallel_sort(all.begin(), all.end(), [](const InstanceVoxel& a, const InstanceVoxel& b) {
        return a.instance != b.instance ? a.instance < b.instance : a.ijk < b.ijk;
    });
    return all;
}

/// The most frequent label of @a voxels; ties go to the smaller id.
int32_t majorityLabel(const InstanceVoxel* begin, const InstanceVoxel* end)
{
    std::vector<int32_t> labels;
    labels.reserve(size_t(end - begin));
    for (const InstanceVoxel* v = begin; v != end; ++v) labels.push_back(v->label);
    std::sort(labels.begin(), labels.end());
    int32_t best = 0;
    size_t bestCount = 0;
    for (size_t i = 0; i < labels.size();) {
        size_t j = i;
        while (j < labels.size() && labels[j] == labels[i]) ++j;
        if (j - i > bestCount) {
            best = labels[i];
            bestCount = j - i;
        }
        i = j;
    }
    return best;
}

} // namespace

std::vector<Stroke> simulateDabs(const Scene& scene, const SimulatedUserParams& params, size_t* instances)
{
    if (!scene.gtInstance) throw InputError("the scene has no gt_instance grid (import a labelled scan)");
    if (!scene.gtLabel) throw InputError("the scene has no gt_label grid (import a labelled scan)");
    if (params.pointsPerDab < 1) throw InputError(fmt::format("points per dab must be at least 1, got {}", params.pointsPerDab));
    if (!(params.radius > 0) || !std::isfinite(params.radius))
        throw InputError(fmt::format("dab radius must be positive, got {}", params.radius));

    const std::vector<InstanceVoxel> voxels = instanceVoxels(*scene.gtInstance, *scene.gtLabel);
    std::mt19937_64 rng(params.seed);
    std::vector<Stroke> dabs;
    size_t dabbed = 0;
    std::vector<size_t> order;
    for (size_t first = 0; first < voxels.size();) {
        size_t last = first;
        while (last < voxels.size() && voxels[last].instance == voxels[first].instance) ++last;
        const InstanceVoxel* begin = voxels.data() + first;
        const size_t n = last - first;
        const int32_t cls = majorityLabel(begin, begin + n);
        if (cls != 0) {
            if (!scene.classes.contains(cls))
                throw InputError(fmt::format("ground-truth class {} of instance {} is not in the class table", cls, begin->instance));
            // A partial Fisher-Yates shuffle: the first k entries are a uniform draw without replacement.
            const size_t k = (n + size_t(params.pointsPerDab) - 1) / size_t(params.pointsPerDab);
            order.resize(n);
            std::iota(order.begin(), order.end(), size_t(0));
            for (size_t i = 0; i < k; ++i) {
                std::swap(order[i], order[i + internal::uniformBelow(rng, n - i)]);
                const openvdb::Vec3d p = scene.gtInstance->indexToWorld(begin[order[i]].ijk);
                Stroke dab;
                dab.kind = Stroke::Kind::Paint;
                dab.classId = cls;
                dab.radius = params.radius;
                dab.points = {Eigen::Vector3d(p.x(), p.y(), p.z())};
                dabs.push_back(std::move(dab));
            }
            ++dabbed;
        }
        first = last;
    }
    if (instances) *instances = dabbed;
    return dabs;
}

} // namespace vdbpaint
