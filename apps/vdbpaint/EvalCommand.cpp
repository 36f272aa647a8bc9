#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>

#include <memory>
#include <sstream>

namespace vdbpaint::cli {

namespace {

/// The Int32 grid named @a name in @a grids. @throw InputError naming @a file if it is missing or
/// of another type.
openvdb::Int32Grid::Ptr int32Grid(const openvdb::GridPtrVec& grids, const std::string& name, const std::string& file)
{
    std::string names;
    for (const auto& g : grids) {
        if (g->getName() == name) {
            if (auto grid = openvdb::gridPtrCast<openvdb::Int32Grid>(g)) return grid;
            throw InputError(fmt::format("{}: grid '{}' holds {} values, expected an int32 label grid", file, name, g->valueType()));
        }
        names += (names.empty() ? "" : ", ") + g->getName();
    }
    throw InputError(fmt::format("{}: no grid named '{}' (grids: {})", file, name, names.empty() ? "none" : names));
}

} // namespace

void addEvalCommand(CLI::App& app)
{
    struct Args {
        std::string file, grid = "label", gt = "gt_label", gtFile;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("eval", "Score a label grid against ground truth: accuracy, class-average accuracy, "
                                               "mean IoU and coverage over the ground-truth voxels");
    cmd->add_option("SCENE", args->file, "A .vdb file holding both grids")->required();
    cmd->add_option("--grid", args->grid, "The predicted labels (any Int32 grid)")->capture_default_str();
    cmd->add_option("--gt", args->gt, "The ground-truth labels (any Int32 grid; 0 = not evaluated)")->capture_default_str();
    cmd->add_option("--gt-file", args->gtFile,
                    "Read the --gt grid from this volume instead (e.g. compare two solvers' labels: --gt label --gt-file other.vdb)");
    cmd->callback([args] {
        openvdb::MetaMap::Ptr meta;
        const openvdb::GridPtrVecPtr grids = readVdb(args->file, &meta);
        const openvdb::Int32Grid::Ptr predicted = int32Grid(*grids, args->grid, args->file);
        const std::string& gtFile = args->gtFile.empty() ? args->file : args->gtFile;
        const openvdb::Int32Grid::Ptr truth = int32Grid(args->gtFile.empty() ? *grids : *readVdb(gtFile), args->gt, gtFile);
        if (predicted->transform() != truth->transform())
            throw InputError(fmt::format("{}: grids '{}' and '{}' ({}) have different transforms", args->file, args->grid, args->gt, gtFile));
        ClassTable classes;
        if (auto text = meta->getMetadata<openvdb::StringMetadata>("vdbpaint_classes")) {
            std::istringstream in(text->value());
            classes = ClassTable::parse(in, args->file + " (metadata vdbpaint_classes)");
        }
        const LabelScores s = evaluateLabels(*predicted, *truth);
        if (s.evaluated == 0) throw InputError(fmt::format("{}: grid '{}' has no labelled voxels to evaluate", args->file, args->gt));
        fmt::print("{} vs {}: overall {:.3f}, class-average {:.3f}, mean IoU {:.3f}, coverage {:.3f} ({} voxels)\n", args->grid,
                   args->gt, s.overallAccuracy, s.classAverageAccuracy, s.meanIoU, s.coverage, s.evaluated);
        fmt::print("{:>5}  {:<20} {:>12} {:>9} {:>7}\n", "id", "name", "gt voxels", "accuracy", "IoU");
        for (const ClassScore& c : s.classes) {
            const ClassInfo* info = classes.find(c.id);
            fmt::print("{:>5}  {:<20} {:>12} {:>9.3f} {:>7.3f}\n", c.id, info ? info->name : "?", c.gtVoxels, c.accuracy, c.iou);
        }
    });
}

} // namespace vdbpaint::cli
