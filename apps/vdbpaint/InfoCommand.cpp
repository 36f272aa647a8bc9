#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/scene/ClassTable.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/VolumeCheck.h"
#include "vdbpaint/core/Error.h"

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

/// --check: prints every problem volumeProblems() finds; @throw InputError when there is one.
void reportProblems(const std::string& file, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta)
{
    const std::vector<std::string> problems = volumeProblems(grids, meta);
    const bool checksum = meta.getMetadata<openvdb::StringMetadata>("vdbpaint_checksum") != nullptr;
    fmt::print("  check: {} problem{}{}\n", problems.size(), problems.size() == 1 ? "" : "s",
               checksum ? "" : " (the file carries no vdbpaint checksum: damage to its voxels cannot be detected)");
    for (const std::string& p : problems) fmt::print("    {}\n", p);
    if (!problems.empty()) throw InputError(fmt::format("{}: {} problem{} found", file, problems.size(), problems.size() == 1 ? "" : "s"));
}

} // namespace

void addInfoCommand(CLI::App& app)
{
    auto file = std::make_shared<std::string>();
    auto check = std::make_shared<bool>(false);
    CLI::App* cmd = app.add_subcommand(
        "info", "Describe a .vdb volume: grids, voxel size, active voxels, bounds, voxels per class, classes, memory");
    cmd->add_option("VOLUME", *file, "A .vdb file (scene or export)")->required();
    cmd->add_flag("--check", *check,
                  "Also check the volume as every command does when it loads it (finite distances, one axis-aligned "
                  "transform, value types and ranges, labels in the class table, the checksum); lists every problem "
                  "and exits 1 if there is one");
    cmd->callback([file, check] {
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
            if (labels && g->getName() == "label_source")
                fmt::print("    label_source: {}\n", describeLabelSources(countLabelSources(*labels)));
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
        if (*check) reportProblems(*file, *grids, *meta);
    });
}

} // namespace vdbpaint::cli
