#include "Commands.h"

#include "vdbpaint/scene/ClassTable.h"
#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/combinable.h>

#include <map>
#include <memory>
#include <sstream>

namespace vdbpaint::cli {

namespace {

/// Active voxels of @a grid per value (class id), counted leaf by leaf in parallel, plus active tiles.
std::map<int, openvdb::Index64> voxelsPerClass(const openvdb::Int32Grid& grid)
{
    tbb::combinable<std::map<int, openvdb::Index64>> partial;
    openvdb::tree::LeafManager<const openvdb::Int32Tree> leaves(grid.tree());
    leaves.foreach([&](const openvdb::Int32Tree::LeafNodeType& leaf, size_t) {
        std::map<int, openvdb::Index64>& counts = partial.local();
        for (auto it = leaf.cbeginValueOn(); it; ++it) ++counts[*it];
    });
    std::map<int, openvdb::Index64> counts;
    partial.combine_each([&](const std::map<int, openvdb::Index64>& part) {
        for (const auto& [id, n] : part) counts[id] += n;
    });
    auto tile = grid.tree().cbeginValueOn();
    tile.setMaxDepth(openvdb::Int32Tree::ValueOnCIter::LEAF_DEPTH - 1);
    for (; tile; ++tile) counts[*tile] += tile.getVoxelCount();
    return counts;
}

} // namespace

void addInfoCommand(CLI::App& app)
{
    auto file = std::make_shared<std::string>();
    CLI::App* cmd = app.add_subcommand(
        "info", "Describe a .vdb volume: grids, voxel size, active voxels, bounds, voxels per class, classes, memory");
    cmd->add_option("VOLUME", *file, "A .vdb file (scene or export)")->required();
    cmd->callback([file] {
        openvdb::MetaMap::Ptr meta;
        openvdb::GridPtrVecPtr grids = readVdb(*file, &meta);
        ClassTable table;
        const auto classes = meta->getMetadata<openvdb::StringMetadata>("vdbpaint_classes");
        if (classes) {
            std::istringstream text(classes->value());
            table = ClassTable::parse(text, *file + " (metadata vdbpaint_classes)");
        }
        fmt::print("{}\n", *file);
        if (auto creator = meta->getMetadata<openvdb::StringMetadata>("creator")) fmt::print("  creator: {}\n", creator->value());
        openvdb::Index64 total = 0;
        for (const auto& g : *grids) {
            const openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
            const openvdb::BBoxd world = g->transform().indexToWorld(box);
            const char* cls = g->getGridClass() == openvdb::GRID_LEVEL_SET   ? " level set"
                              : g->getGridClass() == openvdb::GRID_FOG_VOLUME ? " fog volume"
                                                                             : "";
            fmt::print("  grid '{}': {}{}, voxel {:.4g} m, {} active voxels, {:.2f} MiB\n", g->getName(), g->valueType(), cls,
                       g->voxelSize()[0], g->activeVoxelCount(), double(g->memUsage()) / (1024.0 * 1024.0));
            if (!box.empty())
                fmt::print("    bounds [{:.3f}, {:.3f}, {:.3f}] - [{:.3f}, {:.3f}, {:.3f}] m\n", world.min().x(), world.min().y(),
                           world.min().z(), world.max().x(), world.max().y(), world.max().z());
            const auto labels = openvdb::gridPtrCast<openvdb::Int32Grid>(g);
            if (labels && (g->getName() == "label" || g->getName() == "user_label")) {
                fmt::print("    voxels per class (id name voxels):\n");
                for (const auto& [id, n] : voxelsPerClass(*labels)) {
                    const ClassInfo* info = table.find(id);
                    fmt::print("      {:>3} {:<16} {:>12}\n", id, info ? info->name : "?", n);
                }
            }
            if (g->getName() == "label_q" && g->activeVoxelCount() > 0)
                fmt::print("    {:.2f} bytes per active voxel\n", double(g->memUsage()) / double(g->activeVoxelCount()));
            total += g->memUsage();
        }
        if (classes) {
            fmt::print("  classes (id name r g b):\n");
            std::istringstream lines(classes->value());
            for (std::string line; std::getline(lines, line);)
                if (!line.empty()) fmt::print("    {}\n", line);
        }
        else
            fmt::print("  classes: none\n");
        fmt::print("  memory: {:.2f} MiB in {} grids\n", double(total) / (1024.0 * 1024.0), grids->size());
    });
}

} // namespace vdbpaint::cli
