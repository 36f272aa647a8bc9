#include "Commands.h"

#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>

#include <memory>
#include <sstream>

namespace vdbpaint::cli {

void addInfoCommand(CLI::App& app)
{
    auto file = std::make_shared<std::string>();
    CLI::App* cmd = app.add_subcommand("info", "Describe a .vdb volume: grids, voxel size, active voxels, bounds, classes, memory");
    cmd->add_option("VOLUME", *file, "A .vdb file (scene or export)")->required();
    cmd->callback([file] {
        openvdb::MetaMap::Ptr meta;
        openvdb::GridPtrVecPtr grids = readVdb(*file, &meta);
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
            total += g->memUsage();
        }
        if (auto classes = meta->getMetadata<openvdb::StringMetadata>("vdbpaint_classes")) {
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
