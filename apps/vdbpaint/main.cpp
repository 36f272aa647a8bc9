// vdbpaint: command-line entry point. Subcommands live one per file in this folder.
#include "Commands.h"

#include "vdbpaint/core/Error.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>

int main(int argc, char** argv)
{
    CLI::App app{"vdbpaint: fuse RGB-D sequences into OpenVDB volumes, label them, and export them for "
                 "DCC tools (Houdini, Blender).\nRun 'vdbpaint <command> --help' for a command's options."};
    app.require_subcommand(1);
    bool verbose = false;
    app.add_flag("-v,--verbose", verbose, "Print debug messages");
    vdbpaint::cli::addFuseCommand(app);
    vdbpaint::cli::addInfoCommand(app);
    vdbpaint::cli::addExportCommand(app);
    vdbpaint::cli::addRenderCommand(app);
    vdbpaint::cli::addSampleCommand(app);
    vdbpaint::cli::addAccuracyCommand(app);
    vdbpaint::cli::addImportCommand(app);
    vdbpaint::cli::addSegmentCommand(app);
    vdbpaint::cli::addLabelCommand(app);
    vdbpaint::cli::addEvalCommand(app);
    vdbpaint::cli::addSimulateStrokesCommand(app);
    vdbpaint::cli::addSimulateSessionCommand(app);
    vdbpaint::cli::addTrainCommand(app);
    vdbpaint::cli::addPredictCommand(app);
    app.parse_complete_callback([&] { spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info); });
    // Messages (progress, warnings) go to stderr, so stdout carries only results.
    spdlog::set_default_logger(spdlog::stderr_color_mt("vdbpaint"));
    spdlog::set_pattern("%^%l%$: %v");
    // Past a file-size limit (ulimit -f) a write then fails with a clear error naming the file,
    // instead of the process being killed by SIGXFSZ.
    std::signal(SIGXFSZ, SIG_IGN);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const vdbpaint::InputError& e) {
        std::fprintf(stderr, "vdbpaint: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vdbpaint: internal error: %s\n", e.what());
        return 2;
    }
    return 0;
}
