#include "Commands.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/export/Surface.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <vector>

namespace vdbpaint::cli {

void addExportCommand(CLI::App& app)
{
    struct Args {
        std::string input, vdb, mesh, compression = "blosc";
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("export", "Export a scene for DCC tools: a Houdini/Blender .vdb and/or a PLY mesh");
    cmd->add_option("SCENE", args->input, "Scene volume from fuse or import")->required();
    cmd->add_option("--vdb", args->vdb, "Write surface (level set), density (fog), color, label grids (and prob_<class> fog grids when labelled) here");
    cmd->add_option("--mesh", args->mesh, "Write a binary PLY triangle mesh with per-vertex colour here");
    cmd->add_option("--compression", args->compression, "VDB compression: blosc, zip or none")
        ->check(CLI::IsMember({"blosc", "zip", "none"}))
        ->capture_default_str();
    cmd->callback([args] {
        if (args->vdb.empty() && args->mesh.empty()) throw InputError("export: give --vdb FILE and/or --mesh FILE");
        const Scene scene = Scene::load(args->input);
        if (!args->vdb.empty()) {
            DccExportOptions options;
            options.compression = args->compression;
            const std::vector<std::string> grids = exportDccVdb(scene, args->vdb, options);
            fmt::print("wrote {} ({})\n", args->vdb, fmt::join(grids, ", "));
        }
        if (!args->mesh.empty()) {
            const TriangleMesh mesh = extractTriangleMesh(scene);
            writePly(args->mesh, mesh);
            fmt::print("wrote {} ({} vertices, {} triangles)\n", args->mesh, mesh.points.size(), mesh.triangles.size());
        }
    });
}

} // namespace vdbpaint::cli
