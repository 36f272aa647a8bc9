#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/track/TrajectoryError.h"

#include <fmt/format.h>

#include <memory>

namespace vdbpaint::cli {

namespace {

struct TrajectoryErrorArgs {
    std::string estimate;
    std::string groundTruth;
    TrajectoryErrorOptions options;
};

void runTrajectoryError(const TrajectoryErrorArgs& args)
{
    const Trajectory estimate = readTumTrajectory(args.estimate);
    const Trajectory groundTruth = readTumTrajectory(args.groundTruth);
    const TrajectoryErrorReport r = trajectoryError(estimate, groundTruth, args.options);
    fmt::print("matched {} of {} estimated poses ({} ground-truth poses)\n", r.matched, estimate.size(), groundTruth.size());
    fmt::print("ATE: RMSE {:.2f} cm, mean {:.2f} cm, median {:.2f} cm, max {:.2f} cm (after the best rigid alignment)\n",
               100.0 * r.ateRmse, 100.0 * r.ateMean, 100.0 * r.ateMedian, 100.0 * r.ateMax);
    if (r.rpePairs == 0)
        fmt::print("RPE: no pose pairs {} apart in time\n", args.options.delta);
    else
        fmt::print("RPE over {}: RMSE {:.2f} cm, {:.3f} degrees ({} pairs)\n", args.options.delta,
                   100.0 * r.rpeTranslationRmse, r.rpeRotationRmseDegrees, r.rpePairs);
}

} // namespace

void addTrajectoryErrorCommand(CLI::App& app)
{
    auto args = std::make_shared<TrajectoryErrorArgs>();
    CLI::App* cmd = app.add_subcommand(
        "trajectory-error",
        "Absolute trajectory error (RMSE of positions after the best rigid alignment, Umeyama) and relative pose "
        "error of an estimated camera trajectory against the ground truth, both TUM-format files");
    cmd->add_option("EST", args->estimate, "Estimated trajectory (TUM format: t tx ty tz qx qy qz qw)")
        ->required()
        ->check(CLI::ExistingFile);
    cmd->add_option("GT", args->groundTruth, "Ground-truth trajectory (TUM format)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--max-time-difference", args->options.maxTimeDifference,
                    "Pairs an estimated pose with the nearest ground-truth pose within this time")
        ->check(nonNegative())
        ->capture_default_str();
    cmd->add_option("--delta", args->options.delta,
                    "Time between the two poses of an RPE pair: 1 = per second for timestamps; for frame indices "
                    "at 30 Hz, 30 is per second")
        ->check(positive())
        ->capture_default_str();
    cmd->callback([args] { runTrajectoryError(*args); });
}

} // namespace vdbpaint::cli
