// vdbpaint: command-line entry point. Subcommands live one per file in this folder.
#include "Commands.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

namespace {

/// "bogus: not a vdbpaint command" instead of CLI11's "A subcommand is required", when the first
/// word that is not an option names no command. Returns false after printing the error.
bool firstWordIsACommand(const CLI::App& app, int argc, char** argv)
{
    for (int i = 1; i < argc; ++i) {
        const std::string word = argv[i];
        if (word.rfind("-", 0) == 0) {
            if (word == "--max-memory") ++i; // its value
            continue;
        }
        for (const CLI::App* sub : app.get_subcommands({}))
            if (sub->get_name() == word) return true;
        std::string names;
        for (const CLI::App* sub : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + sub->get_name();
        std::fprintf(stderr, "vdbpaint: error: '%s' is not a vdbpaint command; the commands are: %s\n", word.c_str(), names.c_str());
        return false;
    }
    return true;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"vdbpaint: fuse RGB-D sequences into OpenVDB volumes, label them, and export them for "
                 "DCC tools (Houdini, Blender).\nRun 'vdbpaint <command> --help' for a command's options."};
    app.require_subcommand(1);
    bool verbose = false;
    app.add_flag("-v,--verbose", verbose, "Print debug messages");
    std::string maxMemory;
    app.add_option("--max-memory", maxMemory,
                   "Refuse work estimated to need more memory than this (e.g. 4G, 512M; default: the memory available)");
    // The options above may also follow the command's name.
    app.fallthrough();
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
    vdbpaint::cli::addTrajectoryErrorCommand(app);
    vdbpaint::cli::addBatchCommand(app);
    app.parse_complete_callback([&] {
        spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
        if (!maxMemory.empty()) vdbpaint::setMemoryBudget(vdbpaint::parseByteSize(maxMemory, "--max-memory"));
    });
    // Messages (progress, warnings) go to stderr, so stdout carries only results.
    spdlog::set_default_logger(spdlog::stderr_color_mt("vdbpaint"));
    spdlog::set_pattern("%^%l%$: %v");
    // Past a file-size limit (ulimit -f) a write then fails with a clear error naming the file,
    // instead of the process being killed by SIGXFSZ.
    std::signal(SIGXFSZ, SIG_IGN);
    if (!firstWordIsACommand(app, argc, argv)) return 1;
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help exits 0; every invalid option or argument 1, as every other bad input.
        return app.exit(e) == 0 ? 0 : 1;
    } catch (const vdbpaint::InputError& e) {
        std::fprintf(stderr, "vdbpaint: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vdbpaint: internal error: %s\n", e.what());
        return 2;
    }
    return 0;
}
