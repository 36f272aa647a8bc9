#include "vdbpaint/label/Suggestions.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/VoxelRegions.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>

#include <cmath>

namespace vdbpaint {

namespace {

using openvdb::Coord;

/// The voxels within @a radius metres of a user-labelled voxel (index-space balls).
openvdb::BoolGrid::Ptr nearUserLabels(const Scene& scene, double radius)
{
    openvdb::BoolGrid::Ptr near = openvdb::BoolGrid::create(false);
    if (!scene.userLabel) return near;
    const double r = radius / scene.voxelSize();
    const int reach = static_cast<int>(std::floor(r));
    std::vector<Coord> ball;
    for (int x = -reach; x <= reach; ++x)
        for (int y = -reach; y <= reach; ++y)
            for (int z = -reach; z <= reach; ++z)
                if (x * x + y * y + z * z <= r * r) ball.emplace_back(x, y, z);
    openvdb::BoolGrid::Accessor mark = near->getAccessor();
    for (auto it = scene.userLabel->cbeginValueOn(); it; ++it)
        if (*it != 0)
            for (const Coord& o : ball) mark.setValueOn(it.getCoord() + o, true);
    return near;
}

/// 1 - (p1 - p2) of Q; 1 where nothing is known (no class, or background first) or where the
/// forest's label (@a forest, -1 when none) is another.
float uncertainty(int64_t q, int forest)
{
    const ClassDistribution d = ClassDistribution::unpack(q);
    const int top = d.top();
    if (top <= 0 || (forest >= 0 && forest != top)) return 1.0f;
    const float second = d.count() > 1 ? d.probability(1) : 0.0f;
    return 1.0f - (d.probability(0) - second);
}

/// Over the surface voxels: keys 1 where uncertain (and not near a user label), 0 elsewhere, and
/// the uncertain voxels' uncertainty in @a weights.
openvdb::Int32Grid::Ptr uncertainVoxels(const Scene& scene, const SuggestionParams& params, openvdb::FloatGrid::Ptr& weights)
{
    openvdb::Int32Grid::Ptr keys = openvdb::Int32Grid::create(0);
    keys->tree().topologyUnion(scene.sdf->tree());
    weights = openvdb::FloatGrid::create(0.0f);
    weights->tree().topologyUnion(scene.sdf->tree());
    const openvdb::BoolGrid::Ptr near = nearUserLabels(scene, params.radius);
    const float surface = static_cast<float>(scene.voxelSize());
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(keys->tree());
    leaves.foreach([&](openvdb::Int32Tree::LeafNodeType& leaf, size_t) {
        const Coord origin = leaf.origin();
        const auto* sdf = scene.sdf->tree().probeConstLeaf(origin);
        const auto* q = scene.labelQ ? scene.labelQ->tree().probeConstLeaf(origin) : nullptr;
        const auto* forest = scene.forestLabel ? scene.forestLabel->tree().probeConstLeaf(origin) : nullptr;
        const auto* known = near->tree().probeConstLeaf(origin);
        auto* weight = weights->tree().probeLeaf(origin);
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Index i = it.pos();
            if (!sdf || !(std::abs(sdf->getValue(i)) <= surface)) {
                it.setValueOff();
                weight->setValueOff(i, 0.0f);
                continue;
            }
            const float u = uncertainty(q && q->isValueOn(i) ? q->getValue(i) : 0,
                                        forest && forest->isValueOn(i) ? forest->getValue(i) : -1);
            const bool marked = u >= params.threshold && !(known && known->isValueOn(i));
            it.setValue(marked ? 1 : 0);
            weight->setValueOn(i, marked ? u : 0.0f);
        }
    });
    return keys;
}

} // namespace

std::vector<Suggestion> suggestPaintSpots(const Scene& scene, const SuggestionParams& params, size_t count)
{
    if (!(params.threshold > 0 && params.threshold <= 1))
        throw InputError(fmt::format("suggestion threshold must be in (0, 1], got {}", params.threshold));
    if (!(params.radius > 0) || !std::isfinite(params.radius))
        throw InputError(fmt::format("suggestion radius must be positive, got {}", params.radius));
    openvdb::FloatGrid::Ptr weights;
    const openvdb::Int32Grid::Ptr keys = uncertainVoxels(scene, params, weights);
    std::vector<Suggestion> out;
    for (const VoxelRegion& r : findVoxelRegions(*keys, scene.sdf.get(), weights.get())) {
        if (out.size() >= count) break;
        Suggestion s;
        s.ijk = r.interior;
        s.position = scene.transform()->indexToWorld(r.interior);
        s.score = r.weight;
        s.voxels = r.voxels;
        s.why = r.depth > 0 ? fmt::format("{} uncertain surface voxels (total uncertainty {:.1f}), {:.1f} voxels from their edge",
                                          r.voxels, r.weight, r.depth)
                            : fmt::format("{} uncertain surface voxels (total uncertainty {:.1f}), nothing known around them",
                                          r.voxels, r.weight);
        out.push_back(std::move(s));
    }
    return out;
}

} // namespace vdbpaint
