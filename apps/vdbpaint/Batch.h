#pragma once
// `vdbpaint batch`: what its three files share. BatchCommand.cpp has the options and the local
// and --row runs, BatchScan.cpp one scan's steps (the commands' own, Steps.h), BatchSlurm.cpp
// the job array scripts.
#include "Progress.h"

#include "vdbpaint/batch/Manifest.h"
#include "vdbpaint/batch/ScanRecord.h"
#include "vdbpaint/learn/StreamingForest.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace vdbpaint::cli {

struct SlurmArgs {
    bool submit = false;         ///< --slurm
    std::string partition, time;
    int maxRunning = 0;          ///< 0: no limit
    bool dryRun = false, resubmitFailed = false;
};

struct BatchArgs {
    std::string manifest, model, output;
    std::vector<std::string> exports{"labels", "vdb", "mesh"};
    int jobs = 1, retry = 0, row = -1, threads = 0, iterations = 200;
    bool gather = false;
    SlurmArgs slurm;
};

/// A batch run: its arguments, manifest and model, and where each row's outputs go.
struct BatchRun {
    BatchArgs args;
    Manifest manifest;
    std::filesystem::path outDir;
    uint64_t modelChecksum = 0;
    /// The forest, read when the first scan that is not done runs (a rerun of done scans skips it).
    const StreamingForest& model() const;

    std::filesystem::path rowDir(size_t row) const { return outDir / manifest.rows[row].output; }
    /// The options that change a scan's outputs, as they enter its key.
    std::string optionsText() const;
    std::string key(size_t row) const { return scanKey(manifest.rows[row], modelChecksum, optionsText()); }
    bool exports(const std::string& what) const;
    mutable std::shared_ptr<const StreamingForest> loadedForest; ///< model()'s, once read
};

/// Runs row @a row unless it is done (retrying up to --retry times), writing its outputs and
/// its done- or failure record; returns its state. @a skipped tells whether it was done before.
ScanState runRow(const BatchRun& run, size_t row, const StepProgress& progress, bool& skipped);

/// The arguments of `vdbpaint batch` that run row @a rowArg ("7", or "$SLURM_ARRAY_TASK_ID"),
/// shell-quoted, after the executable; @a threads > 0 adds --threads.
std::string rowCommand(const BatchRun& run, const std::string& rowArg, int threads);

/// @a text in single quotes for a shell.
std::string shellQuote(const std::string& text);

/// --slurm: writes the job array and gather scripts, submits them (or prints them, --dry-run).
void submitToSlurm(const BatchRun& run);

} // namespace vdbpaint::cli
