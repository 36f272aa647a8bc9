#include "vdbpaint/export/DccExport.h"

#include "vdbpaint/export/Surface.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/LabelSource.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <array>
#include <map>
#include <memory>
#include <utility>

namespace vdbpaint {

namespace {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;

/// The prob_<class> grids of dccGrids(), by class id. Each Q leaf yields one float leaf per class
/// it lists (in parallel); the leaves are then added to their class's grid (in parallel by class).
std::vector<openvdb::FloatGrid::Ptr> probabilityGrids(const Scene& scene)
{
    openvdb::tree::LeafManager<const openvdb::Int64Tree> qLeaves(scene.labelQ->tree());
    std::vector<std::vector<std::pair<int, std::unique_ptr<FloatLeaf>>>> perLeaf(qLeaves.leafCount());
    qLeaves.foreach([&](const openvdb::Int64Tree::LeafNodeType& q, size_t n) {
        std::array<FloatLeaf*, ClassTable::kMaxId + 1> leafOf{};
        for (auto it = q.cbeginValueOn(); it; ++it) {
            const ClassDistribution d = ClassDistribution::unpack(*it);
            for (int s = 0; s < d.count(); ++s) {
                const int id = d.classes[s];
                if (id == 0) continue;
                if (!leafOf[id]) {
                    perLeaf[n].emplace_back(id, std::make_unique<FloatLeaf>(q.origin(), 0.0f, false));
                    leafOf[id] = perLeaf[n].back().second.get();
                }
                leafOf[id]->setValueOn(it.pos(), d.probability(s));
            }
        }
    });

    std::map<int, std::vector<std::unique_ptr<FloatLeaf>>> byClass;
    for (auto& leaves : perLeaf)
        for (auto& [id, leaf] : leaves) byClass[id].push_back(std::move(leaf));
    std::vector<decltype(byClass)::value_type*> classes;
    for (auto& entry : byClass) classes.push_back(&entry);
    std::vector<openvdb::FloatGrid::Ptr> grids(classes.size());
    tbb::parallel_for(size_t(0), classes.size(), [&](size_t c) {
        const int id = classes[c]->first;
        openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
        for (auto& leaf : classes[c]->second) grid->tree().addLeaf(leaf.release());
        const ClassInfo* info = scene.classes.find(id);
        grid->setName("prob_" + (info ? info->name : std::to_string(id)));
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        grid->setSaveFloatAsHalf(true);
        grid->setTransform(scene.transform()->copy());
        grids[c] = grid;
    });
    return grids;
}

/// The label_source grid of dccGrids(): the scene's provenance (derived when it has labels and
/// none) on every observed voxel, 0 (none) where nothing is labelled, as "label" is.
openvdb::Int32Grid::Ptr labelSourceGrid(const Scene& scene)
{
    Scene derived = scene; // shares the grids
    ensureLabelSource(derived);
    openvdb::Int32Grid::Ptr source = derived.labelSource ? derived.labelSource->deepCopy() : openvdb::Int32Grid::create(0);
    source->tree().topologyUnion(scene.sdf->tree());
    source->setTransform(scene.transform()->copy());
    source->setName("label_source");
    return source;
}

/// An 8-bit RGB colour as 0..1 floats.
openvdb::Vec3s displayColor(const std::array<uint8_t, 3>& rgb) { return openvdb::Vec3s(rgb[0], rgb[1], rgb[2]) / 255.0f; }

/// The label_color grid of dccGrids(): each voxel of @a label with a class (not 0) holds that
/// class's display colour, RGB 0..1; the others are inactive, background 0.
openvdb::Vec3SGrid::Ptr labelColorGrid(const openvdb::Int32Grid& label, const ClassTable& classes)
{
    std::array<openvdb::Vec3s, ClassTable::kMaxId + 1> palette;
    for (int id = 0; id <= ClassTable::kMaxId; ++id) palette[size_t(id)] = displayColor(classes.colorOf(id));
    openvdb::Vec3SGrid::Ptr grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    grid->tree().topologyUnion(label.tree());
    grid->tree().voxelizeActiveTiles();
    openvdb::tree::LeafManager<openvdb::Vec3STree> leaves(grid->tree());
    leaves.foreach([&](openvdb::Vec3STree::LeafNodeType& leaf, size_t) {
        const openvdb::Int32Tree::LeafNodeType* labels = label.tree().probeConstLeaf(leaf.origin());
        const int32_t tile = labels ? 0 : label.tree().getValue(leaf.origin());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const int32_t id = labels ? labels->getValue(it.pos()) : tile;
            if (id == 0) it.setValueOff();
            else it.setValue(id > 0 && id <= ClassTable::kMaxId ? palette[size_t(id)] : displayColor(classes.colorOf(id)));
        }
    });
    openvdb::tools::pruneInactive(grid->tree());
    grid->setName("label_color");
    grid->setVectorType(openvdb::VEC_INVARIANT);
    grid->setTransform(label.transform().copy());
    return grid;
}

} // namespace

openvdb::GridPtrVec dccGrids(const Scene& scene)
{
    openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);

    // A scan is an open surface, so its flood-filled "inside" is unbounded; sdfToFogVolume would
    // fill it with dense tiles. The fog is instead the inner half of the band: 0 at the surface,
    // ramping to 1 one truncation inside, and empty beyond.
    const float trunc = static_cast<float>(scene.truncation());
    openvdb::FloatGrid::Ptr density = openvdb::FloatGrid::create(0.0f);
    density->setTransform(scene.transform()->copy());
    density->tree().topologyUnion(surface->tree());
    density->tree().voxelizeActiveTiles();
    {
        openvdb::tree::LeafManager<openvdb::FloatTree> leaves(density->tree());
        leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> sdf(surface->tree());
            for (auto it = leaf.beginValueOn(); it; ++it) {
                const float fog = openvdb::math::Clamp(-sdf.getValue(it.getCoord()) / trunc, 0.0f, 1.0f);
                if (fog > 0.0f) it.setValue(fog);
                else {
                    it.setValue(0.0f);
                    it.setValueOff();
                }
            }
        });
    }
    openvdb::tools::pruneInactive(density->tree());
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);

    openvdb::Vec3fGrid::Ptr color = scene.color->deepCopy();
    color->setName("color");
    color->setVectorType(openvdb::VEC_INVARIANT);

    // Labels on the observed voxels; all 0 (unlabeled) until the scene has a label grid.
    openvdb::Int32Grid::Ptr label = scene.label ? scene.label->deepCopy() : openvdb::Int32Grid::create(0);
    label->tree().topologyUnion(scene.sdf->tree());
    label->setTransform(scene.transform()->copy());
    label->setName("label");

    openvdb::GridPtrVec grids{surface, density, color, label, labelSourceGrid(scene), labelColorGrid(*label, scene.classes)};
    if (scene.labelQ)
        for (auto& prob : probabilityGrids(scene)) grids.push_back(prob);
    return grids;
}

std::vector<std::string> exportDccVdb(const Scene& scene, const std::filesystem::path& file,
                                      const DccExportOptions& options)
{
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata(versionString()));
    meta.insertMeta("vdbpaint_classes", openvdb::StringMetadata(scene.classes.toText()));
    const openvdb::GridPtrVec grids = dccGrids(scene);
    writeVdbAtomically(file, grids, meta, options.compression);
    std::vector<std::string> names;
    for (const auto& g : grids) names.push_back(g->getName());
    return names;
}

} // namespace vdbpaint
