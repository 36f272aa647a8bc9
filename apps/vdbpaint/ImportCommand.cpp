#include "Commands.h"
#include "Steps.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/LevelSetImport.h"
#include "vdbpaint/scene/ScanImport.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <vector>

namespace vdbpaint::cli {

namespace {

/// Warns about scan label ids the class table lacks.
void warnUnknownLabels(const ScanData& scan, const ClassTable& classes, const ImportArgs& args)
{
    if (args.classes.empty() || scan.labels.empty()) return;
    std::set<int32_t> unknown;
    for (const int32_t id : scan.labels)
        if (id > 0 && !classes.contains(id)) unknown.insert(id);
    if (!unknown.empty())
        spdlog::warn("{}: {} label ids are not in {} (first: {})", args.scan, unknown.size(), args.classes, *unknown.begin());
}

/// A PLY point cloud or mesh, splatted at --voxel.
Imported importPlyFile(const ImportArgs& args, const ClassTable& classes)
{
    if (!args.grid.empty()) throw InputError(fmt::format("--grid applies to a VDB input, and {} is a PLY file", args.scan));
    ImportParams params;
    params.voxelSize = args.voxel;
    params.truncation = args.trunc > 0 ? args.trunc : 4.0 * args.voxel;
    params.normalNeighbours = args.neighbours;
    if (!args.viewpoint.empty()) {
        if (args.viewpoint.size() != 3)
            throw InputError(fmt::format("--viewpoint takes x,y,z (3 numbers), got {}", args.viewpoint.size()));
        params.viewpoint = Eigen::Vector3d(args.viewpoint[0], args.viewpoint[1], args.viewpoint[2]);
    }
    spdlog::info("reading {}", args.scan);
    const ScanData scan = readPly(args.scan);
    spdlog::info("{}: {} points, {} triangles{}{}{}{}", args.scan, scan.points.size(), scan.triangles.size(),
                 scan.normals.empty() ? "" : ", normals", scan.colors.empty() ? "" : ", colours",
                 scan.labels.empty() ? "" : ", labels", scan.instances.empty() ? "" : ", instances");
    warnUnknownLabels(scan, classes, args);
    spdlog::info("importing at {} m voxels, {} m truncation", params.voxelSize, params.truncation);
    const std::string what = fmt::format("{} points ({} triangles)", scan.points.size(), scan.triangles.size());
    try {
        if (args.into.empty()) return {importScan(scan, params), what};
        Scene scene = Scene::load(args.into);
        spdlog::info("{}: merging into its {} active voxels ({} m voxels, {} m truncation)", args.into, scene.activeVoxelCount(),
                     scene.voxelSize(), scene.truncation());
        importScanInto(scan, params, scene);
        return {std::move(scene), what + " into " + args.into};
    } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}", args.scan, e.what()));
    }
}

/// A level set (and colour) from Houdini, Blender or OpenVDB's tools, at its own voxels and transform.
Imported importVdbFile(const ImportArgs& args, const ClassTable&)
{
    if (!args.plyOnly.empty())
        throw InputError(fmt::format("{} apply to a PLY scan; a VDB's grids set its voxel size and band ({})",
                                     fmt::join(args.plyOnly, ", "), args.scan));
    if (!args.into.empty())
        throw InputError(fmt::format("--into merges a PLY scan; a level set is a scene of its own ({})", args.scan));
    LevelSetSource source;
    Scene scene = importLevelSet(args.scan, LevelSetImportParams{args.grid}, &source);
    const openvdb::Vec3d o = scene.indexOrigin();
    spdlog::info("{}: level set '{}' at {} m voxels, band {} m, voxel (0, 0, 0) at ({}, {}, {}) m, {}", args.scan, source.grid,
                 scene.voxelSize(), scene.truncation(), o.x(), o.y(), o.z(),
                 source.colorGrid.empty() ? "no colour grid (Cd or color)" : "colour from '" + source.colorGrid + "'");
    return {std::move(scene), fmt::format("level set '{}'", source.grid)};
}

using Importer = Imported (*)(const ImportArgs&, const ClassTable&);

/// The reader of each input format, by lower-case extension.
const std::map<std::string, Importer>& importers()
{
    static const std::map<std::string, Importer> kImporters{{".ply", importPlyFile}, {".vdb", importVdbFile}};
    return kImporters;
}

Importer importerFor(const std::string& file)
{
    std::string ext = std::filesystem::path(file).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    const auto it = importers().find(ext);
    if (it == importers().end())
        throw InputError(fmt::format("{}: not a format import reads (.ply point cloud or mesh, .vdb level set)", file));
    return it->second;
}

void runImport(ImportArgs& args)
{
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<tbb::global_control> threads;
    if (args.threads > 0) threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, args.threads);
    importerFor(args.scan);
    checkOutputPath(args.output, {".vdb"}, {args.scan, args.classes, args.into});
    Imported imported = importInput(args);
    const Scene& scene = imported.scene;
    scene.save(args.output);
    const double seconds = secondsSince(start);
    fmt::print("imported {} at {:.6g} m voxels: {} active voxels, {:.1f} MiB, {} gt-labelled voxels, {:.2f} s -> {}\n", imported.what,
               scene.voxelSize(), scene.activeVoxelCount(), double(scene.memoryBytes()) / (1024.0 * 1024.0),
               scene.gtLabel ? scene.gtLabel->activeVoxelCount() : 0, seconds, args.output);
}

} // namespace

Imported importInput(const ImportArgs& args)
{
    const Importer importer = importerFor(args.scan);
    // Read the class table first: a bad one should fail before the long part.
    ClassTable classes;
    if (!args.classes.empty()) classes = ClassTable::read(args.classes);
    Imported imported = importer(args, classes);
    if (!args.classes.empty() || args.into.empty()) imported.scene.classes = classes; // --into keeps the scene's unless given
    return imported;
}

void addImportCommand(CLI::App& app)
{
    auto args = std::make_shared<ImportArgs>();
    CLI::App* cmd = app.add_subcommand(
        "import", "Turn a scan (PLY point cloud or triangle mesh) or a VDB level set (from Houdini, Blender or OpenVDB's tools) "
                  "into a scene volume; PLY vertex 'label' and 'instance' become the ground-truth grids gt_label and gt_instance");
    cmd->add_option("SCAN", args->scan,
                    "PLY file (ascii or binary, points with or without normals, or a mesh), or a VDB file holding a level set "
                    "(and optionally a colour grid 'Cd' or 'color'), chosen by the extension")
        ->required();
    cmd->add_option("-o,--output", args->output, "Output scene volume (.vdb)")->required();
    cmd->add_option("--classes", args->classes, "Class table (lines 'id name [r g b]') stored in the scene");
    cmd->add_option("--grid", args->grid, "VDB input: the level set's grid name (default: its one level set, else 'surface' or 'sdf')");
    CLI::Option_group* ply = cmd->add_option_group("PLY input");
    CLI::Option* voxel = ply->add_option("--voxel", args->voxel, "Voxel size, metres (2 cm suits scans with points 1-3 cm apart)")
                             ->check(positive())
                             ->capture_default_str();
    CLI::Option* trunc =
        ply->add_option("--trunc", args->trunc, "Truncation distance, metres, 1 to 12 voxels (default: 4 voxels, 0.08 at 2 cm)")
            ->check(positive());
    cmd->add_option("--into", args->into,
                    "PLY input: merge the scan into this scene (.vdb) instead of making a new one: its voxel size, truncation "
                    "and transform; sdf and colour are weighted means of both, ground truth added where the scene has none, "
                    "labels kept")
        ->check(CLI::ExistingFile)
        ->excludes(voxel)
        ->excludes(trunc);
    ply->add_option("--viewpoint", args->viewpoint,
                    "x,y,z in metres that estimated normals face (default: the centre of the scan's bounding box)")
        ->delimiter(',');
    ply->add_option("--neighbours", args->neighbours, "Nearest points a normal is estimated from, when the file has none")
        ->check(CLI::Range(3, kMaxNormalNeighbours))
        ->capture_default_str();
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    cmd->callback([args, ply] {
        args->plyOnly.clear();
        for (const CLI::Option* o : ply->get_options())
            if (o->count() > 0) args->plyOnly.push_back(o->get_name());
        runImport(*args);
    });
}

} // namespace vdbpaint::cli
