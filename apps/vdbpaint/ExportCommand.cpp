#include "Commands.h"
#include "Steps.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/export/ClassMeshes.h"
#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/export/Surface.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <vector>

namespace vdbpaint::cli {

namespace {

std::string writeClassMeshes(const ExportArgs& args, const Scene& scene)
{
    ClassMeshOptions options;
    options.colorByLabel = args.meshColor == "label";
    options.creator = versionString();
    std::vector<std::string> written;
    for (const ClassMesh& part : exportClassMeshes(scene, args.meshPerClass, options))
        written.push_back(fmt::format("{} ({} triangles)", part.fileName, part.mesh.triangles.size()));
    return fmt::format("wrote {}: {}", args.meshPerClass, written.empty() ? "nothing, the mesh is empty" : fmt::format("{}", fmt::join(written, ", ")));
}

void runExport(const ExportArgs& args)
{
    checkExportOutputs(args);
    const Scene scene = Scene::load(args.input);
    for (const std::string& line : exportScene(scene, args)) fmt::print("{}\n", line);
}

} // namespace

void checkExportOutputs(const ExportArgs& args)
{
    if (args.vdb.empty() && args.mesh.empty() && args.meshPerClass.empty())
        throw InputError("export: give --vdb FILE, --mesh FILE and/or --mesh-per-class DIR");
    if (!args.vdb.empty()) checkOutputPath(args.vdb, {".vdb"}, {args.input});
    if (!args.mesh.empty()) checkOutputPath(args.mesh, {".ply"}, {args.input});
    checkDistinctOutputs({args.vdb, args.mesh});
    if (!args.meshPerClass.empty()) prepareOutputFolder(args.meshPerClass);
}

std::vector<std::string> exportScene(const Scene& scene, const ExportArgs& args)
{
    const bool byLabel = args.meshColor == "label";
    const auto needsLabels = [&](const char* option) {
        if (!scene.label) throw InputError(fmt::format("{}: {} needs a label grid (run label or predict first)", args.input, option));
    };
    if (byLabel && !args.mesh.empty()) needsLabels("--mesh-color label");
    if (!args.meshPerClass.empty()) needsLabels("--mesh-per-class");
    std::vector<std::string> written;
    if (!args.vdb.empty()) {
        DccExportOptions options;
        options.compression = args.compression;
        const std::vector<std::string> grids = exportDccVdb(scene, args.vdb, options);
        written.push_back(fmt::format("wrote {} ({})", args.vdb, fmt::join(grids, ", ")));
    }
    if (!args.mesh.empty()) {
        TriangleMesh mesh = extractTriangleMesh(scene, /*withColor=*/!byLabel); // label colours replace the fused ones
        if (byLabel) colorVerticesByLabel(mesh, scene.classes);
        writePly(args.mesh, mesh, versionString());
        written.push_back(fmt::format("wrote {} ({} vertices, {} triangles{})", args.mesh, mesh.points.size(), mesh.triangles.size(),
                                      mesh.labels.empty() ? "" : ", per-vertex label"));
    }
    if (!args.meshPerClass.empty()) written.push_back(writeClassMeshes(args, scene));
    return written;
}

void addExportCommand(CLI::App& app)
{
    auto args = std::make_shared<ExportArgs>();
    CLI::App* cmd = app.add_subcommand("export", "Export a scene for DCC tools: a Houdini/Blender .vdb, a PLY mesh and/or one PLY mesh per class");
    cmd->add_option("SCENE", args->input, "Scene volume from fuse, import, label or predict")->required();
    cmd->add_option("--vdb", args->vdb, "Write surface (level set), density (fog), color, label and label_color grids (and prob_<class> fog grids when labelled) here");
    cmd->add_option("--mesh", args->mesh,
                    "Write a binary PLY triangle mesh here, with per-vertex colour, and per-vertex label (int 'label', "
                    "float 'scalar_label') when the scene is labelled");
    cmd->add_option("--mesh-per-class", args->meshPerClass,
                    "Write the labelled mesh as one binary PLY per class into this folder (created if missing): "
                    "<class name>.ply, unlabelled.ply for label 0");
    cmd->add_option("--mesh-color", args->meshColor,
                    "Vertex colours of the meshes: surface (the fused colour) or label (each class's display colour)")
        ->check(CLI::IsMember({"surface", "label"}))
        ->capture_default_str();
    cmd->add_option("--compression", args->compression, "VDB compression: blosc, zip or none")
        ->check(CLI::IsMember({"blosc", "zip", "none"}))
        ->capture_default_str();
    cmd->callback([args] { runExport(*args); });
}

} // namespace vdbpaint::cli
