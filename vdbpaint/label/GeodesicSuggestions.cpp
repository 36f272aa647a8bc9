#include "vdbpaint/label/GeodesicSuggestions.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/UserLabels.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>

namespace vdbpaint {

void checkGeodesicSuggestionParams(const GeodesicSuggestionParams& p)
{
    if (!(p.threshold > 0) || !std::isfinite(p.threshold))
        throw InputError(fmt::format("suggestion cost threshold must be positive, got {}", p.threshold));
    if (!(p.cap >= p.threshold) || !std::isfinite(p.cap))
        throw InputError(fmt::format("suggestion cost cap must be at least the threshold ({}), got {}", p.threshold, p.cap));
    if (!(p.radius > 0) || !std::isfinite(p.radius))
        throw InputError(fmt::format("suggestion radius must be positive, got {}", p.radius));
}

GeodesicSuggester::GeodesicSuggester(const Scene& scene, const GeodesicPartition& partition, const GeodesicSuggestionParams& params)
    : mScene(scene), mPartition(partition), mParams(params)
{
    checkGeodesicSuggestionParams(params);
    mDistances = partition.distances(scene);
}

std::vector<VoxelRegion> GeodesicSuggester::unknownRegions(float threshold) const
{
    const openvdb::Int32Grid& numbers = mPartition.numbers();
    openvdb::Int32Grid::Ptr keys = openvdb::Int32Grid::create(0);
    keys->setTree(std::make_shared<openvdb::Int32Tree>(numbers.tree(), 0, openvdb::TopologyCopy()));
    openvdb::FloatGrid::Ptr weights = openvdb::FloatGrid::create(0.0f);
    weights->setTree(std::make_shared<openvdb::FloatTree>(numbers.tree(), 0.0f, openvdb::TopologyCopy()));
    const float cap = float(mParams.cap);
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(keys->tree());
    leaves.foreach([&](openvdb::Int32Tree::LeafNodeType& leaf, size_t) {
        const auto* number = numbers.tree().probeConstLeaf(leaf.origin());
        auto* weight = weights->tree().probeLeaf(leaf.origin());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const float d = mDistances[uint32_t(number->getValue(it.pos()))];
            const bool unknown = d >= threshold;
            it.setValue(unknown ? 1 : 0);
            weight->setValueOnly(it.pos(), unknown ? std::min(d, cap) : 0.0f);
        }
    });
    return findVoxelRegions(*keys, mScene.sdf.get(), weights.get());
}

std::optional<Suggestion> GeodesicSuggester::next() const
{
    float threshold = float(mParams.threshold);
    std::vector<VoxelRegion> regions = unknownRegions(threshold);
    const auto large = [&] {
        return std::any_of(regions.begin(), regions.end(), [&](const VoxelRegion& r) { return r.voxels >= mParams.minVoxels; });
    };
    while (mParams.minVoxels > 0 && !large() && threshold > float(mParams.threshold) / 16.0f) regions = unknownRegions(threshold *= 0.5f);
    if (regions.empty()) return std::nullopt;
    const VoxelRegion& r = regions.front();
    Suggestion s;
    s.ijk = r.interior;
    s.position = mScene.transform()->indexToWorld(r.interior);
    s.score = r.weight;
    s.voxels = r.voxels;
    s.why = fmt::format("{} surface voxels at least {:g} in path cost from every label (total {:.1f}), {:.1f} voxels from their edge",
                        r.voxels, threshold, r.weight, r.depth);
    return s;
}

void GeodesicSuggester::cover(const openvdb::Vec3d& position)
{
    openvdb::Int32Grid::ConstAccessor numbers = mPartition.numbers().getConstAccessor();
    std::vector<uint32_t> seeds;
    for (const openvdb::Coord& ijk : surfaceVoxelsUnder(mScene, mParams.radius, {Eigen::Vector3d(position.x(), position.y(), position.z())}))
        if (int32_t n = 0; numbers.probeValue(ijk, n)) seeds.push_back(uint32_t(n));
    mPartition.addSeeds(mDistances, seeds);
}

std::vector<Suggestion> suggestGeodesicSpots(const Scene& scene, const GeodesicParams& geodesic, const GeodesicSuggestionParams& params,
                                             size_t count)
{
    checkGeodesicSuggestionParams(params);
    const GeodesicPartition partition(scene, geodesic);
    GeodesicSuggester suggester(scene, partition, params);
    std::vector<Suggestion> out;
    while (out.size() < count) {
        std::optional<Suggestion> s = suggester.next();
        if (!s) break;
        suggester.cover(s->position);
        out.push_back(std::move(*s));
    }
    return out;
}

} // namespace vdbpaint
