#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/ScanImport.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <chrono>
#include <memory>
#include <set>
#include <vector>

namespace vdbpaint::cli {

void addImportCommand(CLI::App& app)
{
    struct Args {
        std::string scan;
        std::string output;
        std::string classes;
        double voxel = 0.02;
        double trunc = 0.0;
        std::vector<double> viewpoint;
        int neighbours = 16;
        int threads = 0;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "import", "Turn a scan (PLY point cloud or triangle mesh) into the grids fusion makes (scene.vdb); vertex "
                  "'label' and 'instance' become the ground-truth grids gt_label and gt_instance");
    cmd->add_option("SCAN", args->scan, "PLY file: ascii or binary, points (with or without normals) or a mesh")->required();
    cmd->add_option("-o,--output", args->output, "Output scene volume (.vdb)")->required();
    cmd->add_option("--voxel", args->voxel, "Voxel size, metres (2 cm suits scans with points 1-3 cm apart)")
        ->check(positive())
        ->capture_default_str();
    cmd->add_option("--trunc", args->trunc, "Truncation distance, metres, 1 to 12 voxels (default: 4 voxels, 0.08 at 2 cm)")
        ->check(positive());
    cmd->add_option("--classes", args->classes, "Class table (lines 'id name [r g b]') stored in the scene");
    cmd->add_option("--viewpoint", args->viewpoint,
                    "x,y,z in metres that estimated normals face (default: the centre of the scan's bounding box)")
        ->delimiter(',');
    cmd->add_option("--neighbours", args->neighbours, "Nearest points a normal is estimated from, when the file has none")
        ->check(CLI::Range(3, kMaxNormalNeighbours))
        ->capture_default_str();
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    cmd->callback([args] {
        using Clock = std::chrono::steady_clock;
        const auto start = Clock::now();
        std::unique_ptr<tbb::global_control> threads;
        if (args->threads > 0)
            threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, args->threads);
        ImportParams params;
        params.voxelSize = args->voxel;
        params.truncation = args->trunc > 0 ? args->trunc : 4.0 * args->voxel;
        params.normalNeighbours = args->neighbours;
        if (!args->viewpoint.empty()) {
            if (args->viewpoint.size() != 3)
                throw InputError(fmt::format("--viewpoint takes x,y,z (3 numbers), got {}", args->viewpoint.size()));
            params.viewpoint = Eigen::Vector3d(args->viewpoint[0], args->viewpoint[1], args->viewpoint[2]);
        }
        checkOutputPath(args->output, {".vdb"}, {args->scan, args->classes});
        // Read the class table first: a bad one should fail before the long part.
        ClassTable classes;
        if (!args->classes.empty()) classes = ClassTable::read(args->classes);

        spdlog::info("reading {}", args->scan);
        const ScanData scan = readPly(args->scan);
        spdlog::info("{}: {} points, {} triangles{}{}{}{}", args->scan, scan.points.size(), scan.triangles.size(),
                     scan.normals.empty() ? "" : ", normals", scan.colors.empty() ? "" : ", colours",
                     scan.labels.empty() ? "" : ", labels", scan.instances.empty() ? "" : ", instances");
        if (!args->classes.empty() && !scan.labels.empty()) {
            std::set<int32_t> unknown;
            for (const int32_t id : scan.labels)
                if (id > 0 && !classes.contains(id)) unknown.insert(id);
            if (!unknown.empty())
                spdlog::warn("{}: {} label ids are not in {} (first: {})", args->scan, unknown.size(), args->classes, *unknown.begin());
        }
        spdlog::info("importing at {} m voxels, {} m truncation", params.voxelSize, params.truncation);
        Scene scene = [&] {
            try {
                return importScan(scan, params);
            } catch (const InputError& e) {
                throw InputError(fmt::format("{}: {}", args->scan, e.what()));
            }
        }();
        scene.classes = classes;
        scene.save(args->output);

        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        const double mib = double(scene.memoryBytes()) / (1024.0 * 1024.0);
        fmt::print("imported {} points ({} triangles) at {} m voxels: {} active voxels, {:.1f} MiB, {} gt-labelled voxels, "
                   "{:.2f} s -> {}\n",
                   scan.points.size(), scan.triangles.size(), params.voxelSize, scene.activeVoxelCount(), mib,
                   scene.gtLabel ? scene.gtLabel->activeVoxelCount() : 0, seconds, args->output);
    });
}

} // namespace vdbpaint::cli
