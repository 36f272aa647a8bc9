#include "vdbpaint/scene/LevelSetImport.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <openvdb/tools/Diagnostics.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <vector>

namespace vdbpaint {

namespace internal {

/// "'name' (float, level set)": how a grid is listed in messages.
std::string describeGrid(const openvdb::GridBase& g)
{
    return fmt::format("'{}' ({}, {})", g.getName(), g.valueType(), openvdb::GridBase::gridClassToString(g.getGridClass()));
}

openvdb::GridBase::Ptr findGrid(const openvdb::GridPtrVec& grids, const std::string& name)
{
    for (const openvdb::GridBase::Ptr& g : grids)
        if (g->getName() == name) return g;
    return nullptr;
}

/// The grid the level set is taken from (see LevelSetImportParams::grid).
openvdb::GridBase::Ptr chooseLevelSet(const openvdb::GridPtrVec& grids, const LevelSetImportParams& params, const std::string& file)
{
    std::vector<std::string> listed;
    for (const openvdb::GridBase::Ptr& g : grids) listed.push_back(describeGrid(*g));
    const std::string all = listed.empty() ? "none" : fmt::format("{}", fmt::join(listed, ", "));
    if (!params.grid.empty()) {
        if (openvdb::GridBase::Ptr g = findGrid(grids, params.grid)) return g;
        throw InputError(fmt::format("{}: no grid named '{}' (grids: {})", file, params.grid, all));
    }
    std::vector<openvdb::GridBase::Ptr> levelSets;
    for (const openvdb::GridBase::Ptr& g : grids)
        if (g->getGridClass() == openvdb::GRID_LEVEL_SET) levelSets.push_back(g);
    if (levelSets.size() == 1) return levelSets.front();
    if (levelSets.size() > 1)
        throw InputError(fmt::format("{}: {} level sets ({}); choose one with --grid NAME", file, levelSets.size(), all));
    for (const char* name : {"surface", "sdf"})
        if (openvdb::GridBase::Ptr g = findGrid(grids, name); g && g->isType<openvdb::FloatGrid>()) return g;
    throw InputError(fmt::format("{}: no level set (a float grid of class level set, or named 'surface' or 'sdf'); grids: {}", file, all));
}

/// The chosen grid as a float level set named "sdf". @throw InputError for a fog volume, another
/// value type, or a grid openvdb::tools::checkLevelSet finds fault with.
openvdb::FloatGrid::Ptr levelSetCopy(const openvdb::GridBase& chosen, const std::string& file)
{
    const std::string where = fmt::format("{}: grid {}", file, describeGrid(chosen));
    if (chosen.getGridClass() == openvdb::GRID_FOG_VOLUME)
        throw InputError(where + " is a fog volume (densities, not signed distances); vdbpaint needs a level set "
                                 "(Houdini: VDB from Polygons with a distance field; OpenVDB: tools::meshToLevelSet)");
    const auto* floats = dynamic_cast<const openvdb::FloatGrid*>(&chosen);
    if (!floats) throw InputError(where + " is not a float grid; a level set holds float signed distances");
    if (const std::string why = transformProblem(chosen.transform()); !why.empty()) throw InputError(where + " " + why);
    openvdb::FloatGrid::Ptr sdf = floats->deepCopy();
    sdf->setGridClass(openvdb::GRID_LEVEL_SET);
    // Checks 1-8: type, class, uniform scale, background, no active tiles, finite, range, symmetric
    // band; not the Eikonal test (9), which rejects usable distances from rough sources.
    if (const std::string problem = openvdb::tools::checkLevelSet(*sdf, 8); !problem.empty())
        throw InputError(fmt::format("{} is not a narrow-band level set: {}", where, problem));
    sdf->setName("sdf");
    return sdf;
}

/// The colour of @a source (any transform) at the active voxels of @a sdf, clamped to 0..1.
openvdb::Vec3fGrid::Ptr colourOnBand(const openvdb::Vec3fGrid& source, const openvdb::FloatGrid& sdf)
{
    openvdb::Vec3fGrid::Ptr color = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.0f));
    color->setName("color");
    color->setTransform(sdf.transform().copy());
    color->tree().topologyUnion(sdf.tree());
    openvdb::tree::LeafManager<openvdb::Vec3fTree> leaves(color->tree());
    leaves.foreach([&](openvdb::Vec3fTree::LeafNodeType& leaf, size_t) {
        const openvdb::Vec3fGrid::ConstAccessor acc = source.getConstAccessor();
        const openvdb::tools::GridSampler<openvdb::Vec3fGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(acc, source.transform());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Vec3f c = sampler.wsSample(sdf.transform().indexToWorld(it.getCoord()));
            it.setValue(openvdb::Vec3f(std::clamp(c[0], 0.0f, 1.0f), std::clamp(c[1], 0.0f, 1.0f), std::clamp(c[2], 0.0f, 1.0f)));
        }
    });
    return color;
}

/// The file's colour grid ("Cd", else "color") on the sdf's voxels, or null when it has none;
/// @a name receives the grid's name.
openvdb::Vec3fGrid::Ptr importedColour(const openvdb::GridPtrVec& grids, const openvdb::FloatGrid& sdf, const std::string& file,
                                       std::string& name)
{
    for (const char* candidate : {"Cd", "color"}) {
        const openvdb::GridBase::Ptr g = findGrid(grids, candidate);
        if (!g) continue;
        const auto colour = openvdb::gridPtrCast<openvdb::Vec3fGrid>(g);
        if (!colour)
            throw InputError(fmt::format("{}: colour grid {} is not a vec3s grid (RGB, 0..1)", file, describeGrid(*g)));
        name = g->getName();
        return colourOnBand(*colour, sdf);
    }
    return nullptr;
}

} // namespace internal

Scene importLevelSet(const std::filesystem::path& file, const LevelSetImportParams& params, LevelSetSource* source)
{
    using namespace internal;
    const std::string name = file.string();
    openvdb::MetaMap::Ptr fileMeta;
    const openvdb::GridPtrVecPtr grids = readVdb(file, &fileMeta);
    const openvdb::GridBase::Ptr chosen = chooseLevelSet(*grids, params, name);
    const openvdb::FloatGrid::Ptr sdf = levelSetCopy(*chosen, name);
    openvdb::GridPtrVec sceneGrids{sdf};
    LevelSetSource used{chosen->getName(), {}};
    if (openvdb::Vec3fGrid::Ptr color = importedColour(*grids, *sdf, name, used.colorGrid)) sceneGrids.push_back(color);
    if (source) *source = used;
    openvdb::MetaMap meta;
    meta.insertMeta("vdbpaint_truncation", openvdb::DoubleMetadata(sdf->background()));
    if (const std::vector<std::string> problems = volumeProblems(sceneGrids, meta); !problems.empty())
        throw InputError(fmt::format("{}: {}", name, problems.front()));
    return Scene::fromCheckedGrids(sceneGrids, meta, name);
}

} // namespace vdbpaint
