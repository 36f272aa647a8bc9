#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/eval/SimulatedUser.h"
#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <memory>

namespace vdbpaint::cli {

void addSimulateStrokesCommand(CLI::App& app)
{
    struct Args {
        std::string scene, output;
        SimulatedUserParams params;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("simulate-strokes", "Write the strokes of a simulated user: one paint dab per N "
                                                           "ground-truth points of each instance (needs gt_label and gt_instance)");
    cmd->add_option("SCENE", args->scene, "Scene volume with ground truth (from import)")->required();
    cmd->add_option("--per-points", args->params.pointsPerDab, "One dab per this many ground-truth voxels of an instance")
        ->check(CLI::Range(1, 1000000000))
        ->capture_default_str();
    cmd->add_option("--radius", args->params.radius, "Dab radius, metres")->check(positive())->capture_default_str();
    cmd->add_option("--seed", args->params.seed, "Seed of the random choice of dab voxels")->capture_default_str();
    cmd->add_option("-o,--output", args->output, "Strokes file to write")->required();
    cmd->callback([args] {
        checkOutputPath(args->output, {}, {args->scene});
        const Scene scene = Scene::load(args->scene);
        for (const auto& [grid, name] : {std::pair{scene.gtInstance, "gt_instance"}, std::pair{scene.gtLabel, "gt_label"}})
            if (!grid) throw InputError(fmt::format("{}: no Int32 grid '{}' (import a labelled scan first)", args->scene, name));
        size_t instances = 0;
        const std::vector<Stroke> dabs = simulateDabs(scene, args->params, &instances);
        writeFileAtomically(args->output, [&](std::ostream& out) {
            fmt::print(out, "# {} simulate-strokes {} --per-points {} --radius {} --seed {}: {} dabs on {} instances\n",
                       versionString(), args->scene, args->params.pointsPerDab, args->params.radius, args->params.seed, dabs.size(),
                       instances);
            for (const Stroke& dab : dabs) fmt::print(out, "{}\n", formatStroke(dab));
        });
        fmt::print("{} dabs on {} instances written to {}\n", dabs.size(), instances, args->output);
    });
}

} // namespace vdbpaint::cli
