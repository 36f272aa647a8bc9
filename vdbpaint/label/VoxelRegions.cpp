#include "vdbpaint/label/VoxelRegions.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <limits>
#include <memory>
#include <queue>

namespace vdbpaint {

namespace {

using openvdb::Coord;
using IndexAccessor = openvdb::Int32Grid::ConstAccessor;
using ExtentAccessor = openvdb::FloatGrid::ConstAccessor;

struct Step {
    Coord offset;
    int cost; ///< chamfer cost, thirds of a voxel
};

/// The 26 neighbour offsets: face steps cost 3, edge steps 4, corner steps 5.
const std::array<Step, 26>& neighbourSteps()
{
    static const std::array<Step, 26> steps = [] {
        std::array<Step, 26> out{};
        size_t n = 0;
        for (int x = -1; x <= 1; ++x)
            for (int y = -1; y <= 1; ++y)
                for (int z = -1; z <= 1; ++z)
                    if (const int axes = std::abs(x) + std::abs(y) + std::abs(z); axes > 0)
                        out[n++] = {Coord(x, y, z), axes == 1 ? 3 : axes == 2 ? 4 : 5};
        return out;
    }();
    return steps;
}

/// The marked voxels in tree order, and a grid of each one's position among them (-1 on the
/// unmarked domain voxels, inactive outside the domain).
struct Marked {
    std::vector<Coord> voxels;
    std::vector<int32_t> keys;
    openvdb::Int32Grid::Ptr index;
};

Marked markedVoxels(const openvdb::Int32Grid& keys)
{
    Marked m;
    m.index = openvdb::Int32Grid::create(-1);
    openvdb::Int32Grid::Accessor index = m.index->getAccessor();
    for (auto leaf = keys.tree().cbeginLeaf(); leaf; ++leaf)
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            if (*it <= 0) {
                index.setValueOn(it.getCoord(), -1);
                continue;
            }
            index.setValueOn(it.getCoord(), static_cast<int32_t>(m.voxels.size()));
            m.voxels.push_back(it.getCoord());
            m.keys.push_back(*it);
        }
    return m;
}

/// Marks the region of @a seed (its key, 26-connected) as @a id in @a region; returns its voxels.
std::vector<int32_t> floodFill(const Marked& m, IndexAccessor& index, int32_t seed, int32_t id, std::vector<int32_t>& region)
{
    std::vector<int32_t> members{seed};
    region[size_t(seed)] = id;
    for (size_t head = 0; head < members.size(); ++head)
        for (const Step& s : neighbourSteps()) {
            int32_t j = -1;
            if (!index.probeValue(m.voxels[size_t(members[head])] + s.offset, j) || j < 0 || region[size_t(j)] >= 0 ||
                m.keys[size_t(j)] != m.keys[size_t(seed)])
                continue;
            region[size_t(j)] = id;
            members.push_back(j);
        }
    return members;
}

/// The accessors a border test needs; @c extent null when there is no extent.
struct Lookup {
    IndexAccessor index;
    std::unique_ptr<ExtentAccessor> extent;
};

/// Whether @a voxel has a 26-neighbour in the domain outside region @a id, or outside the extent.
bool onBorder(const Coord& voxel, int32_t id, Lookup& at, const std::vector<int32_t>& region)
{
    for (const Step& s : neighbourSteps()) {
        const Coord n = voxel + s.offset;
        int32_t j = -1;
        if (at.index.probeValue(n, j) ? j < 0 || region[size_t(j)] != id : at.extent && !at.extent->isValueOn(n)) return true;
    }
    return false;
}

/// depth[i] := chamfer distance (thirds of a voxel) of each member to the border of region @a id,
/// by Dijkstra from every border voxel. Returns false when the region has no border.
bool borderDistances(const Marked& m, Lookup& at, const std::vector<int32_t>& members, int32_t id,
                     const std::vector<int32_t>& region, std::vector<int>& depth)
{
    using Entry = std::pair<int, int32_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
    for (const int32_t i : members) {
        depth[size_t(i)] = std::numeric_limits<int>::max();
        if (onBorder(m.voxels[size_t(i)], id, at, region)) queue.push({depth[size_t(i)] = 0, i});
    }
    if (queue.empty()) return false;
    while (!queue.empty()) {
        const auto [d, i] = queue.top();
        queue.pop();
        if (d > depth[size_t(i)]) continue;
        for (const Step& s : neighbourSteps()) {
            int32_t j = -1;
            if (!at.index.probeValue(m.voxels[size_t(i)] + s.offset, j) || j < 0 || region[size_t(j)] != id) continue;
            if (d + s.cost < depth[size_t(j)]) queue.push({depth[size_t(j)] = d + s.cost, j});
        }
    }
    return true;
}

/// The region of @a members, or nothing (key 0) when none of its voxels is eligible.
VoxelRegion describeRegion(const Marked& m, const std::vector<int32_t>& members, bool bordered, const std::vector<int>& depth,
                           const openvdb::FloatGrid* weights, const std::function<bool(const Coord&)>& eligible)
{
    VoxelRegion r;
    r.voxels = members.size();
    openvdb::Vec3d centroid(0.0);
    for (const int32_t i : members) centroid += m.voxels[size_t(i)].asVec3d() / double(members.size());
    r.weight = double(members.size());
    if (weights) {
        openvdb::FloatGrid::ConstAccessor weight = weights->getConstAccessor();
        r.weight = 0;
        for (const int32_t i : members) r.weight += double(weight.getValue(m.voxels[size_t(i)]));
    }
    // Deepest (0 for all without border), then nearest the centroid, then the smaller coordinate.
    int bestDepth = -1;
    double bestDistance = 0;
    for (const int32_t i : members) {
        const Coord& c = m.voxels[size_t(i)];
        const int d = bordered ? depth[size_t(i)] : 0;
        const double distance = (c.asVec3d() - centroid).lengthSqr();
        if (d < bestDepth || (d == bestDepth && (distance > bestDistance || (distance == bestDistance && !(c < r.interior)))) ||
            (eligible && !eligible(c)))
            continue;
        bestDepth = d;
        bestDistance = distance;
        r.interior = c;
        r.key = m.keys[size_t(i)];
    }
    r.depth = bestDepth > 0 ? bestDepth / 3.0 : 0.0;
    return r;
}

} // namespace

std::vector<VoxelRegion> findVoxelRegions(const openvdb::Int32Grid& keys, const openvdb::FloatGrid* extent,
                                          const openvdb::FloatGrid* weights,
                                          const std::function<bool(const openvdb::Coord&)>& eligible)
{
    const Marked m = markedVoxels(keys);
    Lookup at{m.index->getConstAccessor(), extent ? std::make_unique<ExtentAccessor>(extent->getConstAccessor()) : nullptr};
    std::vector<int32_t> region(m.voxels.size(), -1);
    std::vector<int> depth(m.voxels.size(), 0);
    std::vector<VoxelRegion> regions;
    int32_t id = 0;
    for (int32_t seed = 0; seed < static_cast<int32_t>(m.voxels.size()); ++seed) {
        if (region[size_t(seed)] >= 0) continue;
        const std::vector<int32_t> members = floodFill(m, at.index, seed, id, region);
        const bool bordered = borderDistances(m, at, members, id, region, depth);
        if (VoxelRegion r = describeRegion(m, members, bordered, depth, weights, eligible); r.key > 0) regions.push_back(r);
        ++id;
    }
    std::sort(regions.begin(), regions.end(), [](const VoxelRegion& a, const VoxelRegion& b) {
        if (a.weight != b.weight) return a.weight > b.weight;
        if (a.voxels != b.voxels) return a.voxels > b.voxels;
        return a.interior < b.interior;
    });
    return regions;
}

} // namespace vdbpaint
