#include "vdbpaint/scene/VolumeCheck.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/ClassTable.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <sstream>

namespace vdbpaint {

namespace internal {

/// Voxels (or tiles) failing a check: how many, and the first in index order of leaves.
struct BadValues {
    openvdb::Index64 count = 0;
    openvdb::Coord first;
    void add(const BadValues& o)
    {
        if (o.count && (!count || o.first < first)) first = o.first;
        count += o.count;
    }
};

/// Active values of @a grid for which @a bad is true, leaf by leaf in parallel, then active tiles.
template<typename GridT, typename Bad>
BadValues findBad(const GridT& grid, const Bad& bad)
{
    using TreeT = typename GridT::TreeType;
    openvdb::tree::LeafManager<const TreeT> leaves(grid.tree());
    BadValues found = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.leafCount()), BadValues{},
        [&](const tbb::blocked_range<size_t>& range, BadValues acc) {
            for (size_t i = range.begin(); i < range.end(); ++i)
                for (auto it = leaves.leaf(i).cbeginValueOn(); it; ++it)
                    if (bad(*it)) acc.add({1, it.getCoord()});
            return acc;
        },
        [](BadValues a, const BadValues& b) { a.add(b); return a; });
    auto tile = grid.tree().cbeginValueOn();
    tile.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
    for (; tile; ++tile)
        if (bad(*tile)) found.add({1, tile.getCoord()});
    return found;
}

/// "grid 'name': N active voxels are <what> (the first at (x, y, z))", or nothing.
template<typename GridT, typename Bad>
void reportBad(const GridT& grid, const Bad& bad, const std::string& what, std::vector<std::string>& problems)
{
    const BadValues b = findBad(grid, bad);
    if (b.count)
        problems.push_back(fmt::format("grid '{}': {} active voxels are {} (the first at index ({}, {}, {}))", grid.getName(),
                                       b.count, what, b.first.x(), b.first.y(), b.first.z()));
}


/// The class table stored in the metadata, if any (a damaged one is a problem).
std::optional<ClassTable> storedClasses(const openvdb::MetaMap& meta, std::vector<std::string>& problems)
{
    const auto text = meta.getMetadata<openvdb::StringMetadata>("vdbpaint_classes");
    if (!text) return std::nullopt;
    try {
        std::istringstream in(text->value());
        return ClassTable::parse(in, "metadata vdbpaint_classes");
    } catch (const InputError& e) {
        problems.push_back(e.what());
        return std::nullopt;
    }
}

/// FNV-1a over the 64-bit words of @a bytes (then its tail bytes), continuing from @a h.
uint64_t fnv1a(const void* bytes, size_t n, uint64_t h)
{
    const auto* p = static_cast<const unsigned char*>(bytes);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        uint64_t word;
        std::memcpy(&word, p + i, 8);
        h = (h ^ word) * 0x100000001b3ULL;
    }
    for (; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
    return h;
}

/// SplitMix64's finaliser: per-leaf hashes summed in any order still depend on every bit.
uint64_t mix(uint64_t x)
{
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

constexpr uint64_t kFnvBasis = 0xcbf29ce484222325ULL;

/// The hash of everything of @a grid a command may read: each leaf's origin, active mask and all
/// its values (the sign of an inactive level-set value says inside or outside), every tile with
/// its state, the background and the transform; a sum of per-part hashes, so any order gives it.
template<typename GridT>
uint64_t gridHash(const GridT& grid)
{
    using TreeT = typename GridT::TreeType;
    openvdb::tree::LeafManager<const TreeT> leaves(grid.tree());
    uint64_t sum = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.leafCount()), uint64_t(0),
        [&](const tbb::blocked_range<size_t>& range, uint64_t acc) {
            for (size_t i = range.begin(); i < range.end(); ++i) {
                const auto& leaf = leaves.leaf(i);
                uint64_t h = fnv1a(leaf.origin().data(), sizeof(openvdb::Int32) * 3, kFnvBasis);
                h = fnv1a(&leaf.getValueMask(), sizeof(leaf.getValueMask()), h);
                acc += mix(fnv1a(leaf.buffer().data(), sizeof(typename TreeT::ValueType) * TreeT::LeafNodeType::SIZE, h));
            }
            return acc;
        },
        [](uint64_t a, uint64_t b) { return a + b; });
    auto tile = grid.tree().cbeginValueAll();
    tile.setMaxDepth(TreeT::ValueAllCIter::LEAF_DEPTH - 1);
    for (; tile; ++tile) {
        const openvdb::Coord c = tile.getCoord();
        const auto value = *tile;
        const uint64_t state = uint64_t(tile.getDepth()) << 1 | uint64_t(tile.isValueOn());
        sum += mix(fnv1a(c.data(), sizeof(openvdb::Int32) * 3, fnv1a(&value, sizeof(value), kFnvBasis ^ state)));
    }
    const auto background = grid.background();
    const openvdb::Mat4d m = grid.transform().baseMap()->getAffineMap()->getMat4();
    return sum + mix(fnv1a(m.asPointer(), sizeof(double) * 16, fnv1a(&background, sizeof(background), kFnvBasis)));
}

/// gridHash of a grid of one of the types vdbpaint writes; nullopt for other types.
std::optional<uint64_t> anyGridHash(const openvdb::GridBase& g)
{
    if (const auto* f = dynamic_cast<const openvdb::FloatGrid*>(&g)) return gridHash(*f);
    if (const auto* v = dynamic_cast<const openvdb::Vec3fGrid*>(&g)) return gridHash(*v);
    if (const auto* i = dynamic_cast<const openvdb::Int32Grid*>(&g)) return gridHash(*i);
    if (const auto* l = dynamic_cast<const openvdb::Int64Grid*>(&g)) return gridHash(*l);
    return std::nullopt;
}

} // namespace internal

std::string transformProblem(const openvdb::math::Transform& t)
{
    if (!t.isLinear()) return "has a non-linear (frustum) transform";
    const openvdb::Mat4d m = t.baseMap()->getAffineMap()->getMat4();
    const double s = m(0, 0);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (i != j && std::abs(m(i, j)) > 1e-9 * std::abs(s)) return "has a rotated or sheared transform (vdbpaint needs axis-aligned voxels)";
    if (!(s > 0 && m(1, 1) > 0 && m(2, 2) > 0))
        return fmt::format("has a negative or zero voxel size ({}, {}, {}): a mirrored transform", s, m(1, 1), m(2, 2));
    if (std::abs(m(1, 1) - s) > 1e-6 * s || std::abs(m(2, 2) - s) > 1e-6 * s)
        return fmt::format("has non-uniform voxels ({}, {}, {} m)", s, m(1, 1), m(2, 2));
    if (!std::isfinite(m(3, 0)) || !std::isfinite(m(3, 1)) || !std::isfinite(m(3, 2)))
        return fmt::format("has a translation that is not finite ({}, {}, {})", m(3, 0), m(3, 1), m(3, 2));
    if (s < kMinVoxelSize || s > kMaxVoxelSize)
        return fmt::format("has a voxel size of {} m, outside {}-{} m", s, kMinVoxelSize, kMaxVoxelSize);
    return {};
}

namespace internal {

/// The value type each grid a scene uses must have (GridBase::valueType()).
const std::map<std::string, std::string>& expectedTypes()
{
    static const std::map<std::string, std::string> kTypes = {
        {"sdf", "float"},          {"weight", "float"},      {"color", "vec3s"},        {"label", "int32"},
        {"user_label", "int32"},   {"gt_label", "int32"},    {"gt_instance", "int32"},  {"forest_label", "int32"},
        {"segment", "int32"},      {"label_q", "int64"},     {"label_source", "int32"},
    };
    return kTypes;
}

bool isClassGrid(const std::string& name) { return name == "label" || name == "user_label" || name == "forest_label"; }

/// The value checks of one grid of a scene (its type already checked).
void checkValues(const openvdb::GridBase& g, const std::optional<ClassTable>& classes, std::vector<std::string>& problems)
{
    const std::string& name = g.getName();
    const auto known = [&](int id) { return classes ? classes->contains(id) : id >= 0 && id <= ClassTable::kMaxId; };
    const std::string unknown = classes ? "classes missing from the class table" : "ids outside 0..255";
    if (const auto* f = dynamic_cast<const openvdb::FloatGrid*>(&g)) {
        if (name == "weight") reportBad(*f, [](float w) { return !(w >= 0.0f) || !std::isfinite(w); }, "negative or not finite", problems);
        else reportBad(*f, [](float d) { return !std::isfinite(d); }, "NaN or infinite", problems);
    } else if (const auto* c = dynamic_cast<const openvdb::Vec3fGrid*>(&g)) {
        reportBad(*c, [](const openvdb::Vec3f& v) { return !std::isfinite(v[0] + v[1] + v[2]); }, "NaN or infinite", problems);
    } else if (const auto* i = dynamic_cast<const openvdb::Int32Grid*>(&g)) {
        if (isClassGrid(name)) reportBad(*i, [&](int id) { return id != 0 && !known(id); }, unknown, problems);
        else if (name == "segment") reportBad(*i, [](int id) { return id < 0; }, "negative segment ids", problems);
        else if (name == "label_source")
            reportBad(*i, [](int s) { return s < 0 || s >= kLabelSourceCount; }, "label sources outside 0..3", problems);
    } else if (const auto* q = dynamic_cast<const openvdb::Int64Grid*>(&g)) {
        reportBad(*q, [&](int64_t packed) {
            const ClassDistribution d = ClassDistribution::unpack(packed);
            int mass = 0;
            for (int s = 0; s < ClassDistribution::kSlots; ++s) {
                mass += d.quanta[s];
                if (d.quanta[s] > 0 && !known(d.classes[s])) return true;
            }
            return mass > 255 + ClassDistribution::kSlots; // each slot rounds by at most one quantum
        }, "not a well-formed distribution (" + unknown + ", or probabilities above 1)", problems);
    }
}

/// Type, transform and background of the grids a scene uses.
void checkStructure(const openvdb::GridBase& sdf, const openvdb::GridPtrVec& grids, std::vector<std::string>& problems)
{
    if (const std::string why = transformProblem(sdf.transform()); !why.empty()) problems.push_back("grid 'sdf' " + why);
    const float background = static_cast<const openvdb::FloatGrid&>(sdf).background();
    if (!(background > 0.0f) || !std::isfinite(background))
        problems.push_back(fmt::format("grid 'sdf': its background (the truncation) is {}, not a positive number", background));
    for (const auto& g : grids) {
        const auto expected = expectedTypes().find(g->getName());
        if (expected == expectedTypes().end() || g.get() == &sdf) continue;
        if (g->valueType() != expected->second)
            problems.push_back(fmt::format("grid '{}' holds {} values, expected {}", g->getName(), g->valueType(), expected->second));
        else if (g->transform() != sdf.transform())
            problems.push_back(fmt::format("grid '{}' has another transform than grid 'sdf' (voxel {} m against {} m)", g->getName(),
                                           g->voxelSize()[0], sdf.voxelSize()[0]));
    }
}

/// Each grid listed in the "vdbpaint_checksum" metadata must be present with the same hash.
void checkChecksum(const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta, std::vector<std::string>& problems)
{
    const auto stored = meta.getMetadata<openvdb::StringMetadata>("vdbpaint_checksum");
    if (!stored) return;
    std::istringstream entries(stored->value());
    for (std::string entry; std::getline(entries, entry, ',');) {
        const size_t colon = entry.rfind(':');
        const std::string name = entry.substr(0, colon);
        const openvdb::GridBase* grid = nullptr;
        for (const auto& g : grids)
            if (g->getName() == name) grid = g.get();
        const std::optional<uint64_t> hash = grid ? anyGridHash(*grid) : std::nullopt;
        if (colon == std::string::npos) problems.push_back("metadata vdbpaint_checksum is damaged");
        else if (!grid) problems.push_back(fmt::format("grid '{}' was written with the file but is missing: the file is damaged", name));
        else if (!hash || fmt::format("{:016x}", *hash) != entry.substr(colon + 1))
            problems.push_back(fmt::format("grid '{}' is damaged: its voxels differ from those written (checksum mismatch)", name));
    }
}

} // namespace internal

std::vector<std::string> volumeProblems(const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta)
{
    using namespace internal;
    std::vector<std::string> problems;
    const openvdb::GridBase* sdf = nullptr;
    for (const auto& g : grids)
        if (g->getName() == "sdf") sdf = g.get();
    if (!sdf) return {"not a vdbpaint scene (no grid named 'sdf')"};
    if (sdf->valueType() != "float") return {fmt::format("grid 'sdf' holds {} values, expected float", sdf->valueType())};
    checkStructure(*sdf, grids, problems);
    const std::optional<ClassTable> classes = storedClasses(meta, problems);
    for (const auto& g : grids) {
        const auto expected = expectedTypes().find(g->getName());
        if (expected != expectedTypes().end() && g->valueType() == expected->second) checkValues(*g, classes, problems);
    }
    checkChecksum(grids, meta, problems);
    return problems;
}

std::string volumeChecksum(const openvdb::GridPtrVec& grids)
{
    std::string text;
    for (const auto& g : grids)
        if (const std::optional<uint64_t> hash = internal::anyGridHash(*g))
            text += fmt::format("{}{}:{:016x}", text.empty() ? "" : ",", g->getName(), *hash);
    return text;
}

} // namespace vdbpaint
