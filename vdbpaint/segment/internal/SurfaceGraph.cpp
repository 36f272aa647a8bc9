#include "vdbpaint/segment/internal/SurfaceGraph.h"

#include "vdbpaint/scene/SdfGradient.h"

#include <openvdb/tree/LeafManager.h>

#include <cmath>
#include <numeric>

namespace vdbpaint::internal {

std::vector<openvdb::Coord> surfaceNeighbourOffsets(bool forwardOnly)
{
    std::vector<openvdb::Coord> offsets;
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
                const openvdb::Coord o(dx, dy, dz);
                const int steps = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (steps == 0 || steps > 2 || (forwardOnly && !(openvdb::Coord(0) < o))) continue;
                offsets.push_back(o);
            }
    return offsets;
}

std::vector<SurfaceVoxel> numberSurfaceVoxels(const Scene& scene, IndexTree& index, int normalRadius)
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
    if (normalRadius > 0) smoothSurfaceNormals(index, voxels, normalRadius);
    return voxels;
}

void smoothSurfaceNormals(const IndexTree& index, std::vector<SurfaceVoxel>& voxels, int radius)
{
    std::vector<openvdb::Vec3f> smoothed(voxels.size());
    openvdb::tree::LeafManager<const IndexTree> leaves(index);
    leaves.foreach([&](const IndexLeaf& leaf, size_t) {
        openvdb::tree::ValueAccessor<const IndexTree, false> acc(index);
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const openvdb::Coord centre = it.getCoord();
            openvdb::Vec3f sum(0.0f);
            for (int dx = -radius; dx <= radius; ++dx)
                for (int dy = -radius; dy <= radius; ++dy)
                    for (int dz = -radius; dz <= radius; ++dz) {
                        int32_t j;
                        if (acc.probeValue(centre.offsetBy(dx, dy, dz), j)) sum += voxels[size_t(j)].normal;
                    }
            const float length = sum.length();
            smoothed[size_t(*it)] = length > 0 ? sum / length : openvdb::Vec3f(0.0f);
        }
    });
    for (size_t i = 0; i < voxels.size(); ++i) voxels[i].normal = smoothed[i];
}

} // namespace vdbpaint::internal
