// `vdbpaint batch`: label every scan of a manifest with a forest, resumably; one row (--row, what
// a Slurm array task runs), the summary of a finished array (--gather), or a Slurm job array
// (--slurm, BatchSlurm.cpp).
#include "Batch.h"
#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Checksum.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/learn/ForestFile.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <map>
#include <memory>

namespace vdbpaint::cli {

namespace fs = std::filesystem;

std::string BatchRun::optionsText() const
{
    std::vector<std::string> sorted = args.exports;
    std::sort(sorted.begin(), sorted.end());
    return fmt::format("export={} iterations={}", fmt::join(sorted, ","), args.iterations);
}

const StreamingForest& BatchRun::model() const
{
    if (!loadedForest) loadedForest = std::make_shared<const StreamingForest>(loadForest(args.model));
    return *loadedForest;
}

bool BatchRun::exports(const std::string& what) const
{
    return std::find(args.exports.begin(), args.exports.end(), what) != args.exports.end();
}

std::string shellQuote(const std::string& text)
{
    std::string quoted = "'";
    for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return quoted + "'";
}

std::string rowCommand(const BatchRun& run, const std::string& rowArg, int threads)
{
    const BatchArgs& a = run.args;
    std::string command = fmt::format("batch {} --model {} -o {} --export {} --iterations {} --retry {} --row {}", shellQuote(a.manifest),
                                      shellQuote(a.model), shellQuote(a.output), fmt::join(a.exports, ","), a.iterations, a.retry, rowArg);
    if (threads > 0) command += fmt::format(" --threads {}", threads);
    return command;
}

namespace {

/// --threads, else SLURM_CPUS_PER_TASK (an array task's share of its node), else inside a Slurm
/// job SLURM_CPUS_ON_NODE (the CPUs it was given: one unless asked), else 0: all cores.
int threadCount(const BatchArgs& args)
{
    if (args.threads > 0) return args.threads;
    for (const char* name : {"SLURM_CPUS_PER_TASK", "SLURM_CPUS_ON_NODE"})
        if (const char* cpus = std::getenv(name)) return std::max(0, std::atoi(cpus));
    return 0;
}

std::unique_ptr<tbb::global_control> limitThreads(int threads)
{
    if (threads <= 0) return nullptr;
    return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
}

/// The manifest and model of @a args (paths made absolute, for --row commands run elsewhere);
/// reports the manifest's bad rows.
BatchRun openRun(BatchArgs args)
{
    for (std::string* path : {&args.manifest, &args.model, &args.output}) *path = fs::absolute(*path).lexically_normal().string();
    BatchRun run{args, readManifest(args.manifest), args.output, 0, nullptr};
    prepareOutputFolder(run.outDir);
    run.modelChecksum = fileChecksum(args.model);
    for (const std::string& error : run.manifest.errors()) spdlog::error("{}", error);
    return run;
}

std::vector<ScanState> currentStates(const BatchRun& run)
{
    std::vector<ScanState> states;
    for (size_t row = 0; row < run.manifest.rows.size(); ++row) states.push_back(scanState(run.manifest.rows[row], run.rowDir(row), run.key(row)));
    return states;
}

void writeSummary(const BatchRun& run, const std::vector<ScanState>& states)
{
    const std::string text = summaryText(run.manifest, states);
    writeFileAtomically(run.outDir / "summary.tsv", [&](std::ostream& out) { out << text; });
}

/// One line on stdout for row @a row in @a state.
void reportRow(const BatchRun& run, size_t row, const ScanState& state, bool skipped)
{
    const std::string& id = run.manifest.rows[row].id;
    if (state.status == ScanStatus::Done) {
        const ScanRecord& r = *state.record;
        if (skipped) fmt::print("{}: done earlier, skipped\n", id);
        else
            fmt::print("{}: labelled in {:.2f} s, {} band voxels{} -> {}\n", id, r.seconds, r.bandVoxels,
                       r.accuracy ? fmt::format(", accuracy {:.3f}", *r.accuracy) : "", run.rowDir(row).string());
    } else {
        fmt::print("{}: failed: {}\n", id.empty() ? fmt::format("line {}", run.manifest.rows[row].line) : id, state.error);
    }
    std::fflush(stdout);
}

/// The closing line; throws InputError (exit status 1) when a scan failed or is not done.
void finish(const BatchRun& run, const std::vector<ScanState>& states, size_t labelled)
{
    std::vector<std::string> failed;
    size_t done = 0;
    for (size_t row = 0; row < states.size(); ++row) {
        if (states[row].status == ScanStatus::Done) ++done;
        else failed.push_back(fmt::format("{} ({})", row, run.manifest.rows[row].id.empty() ? "bad row" : run.manifest.rows[row].id));
    }
    fmt::print("batch: {} scans, {} done ({} labelled now), {} not done -> {}\n", states.size(), done, labelled, failed.size(),
               (run.outDir / "summary.tsv").string());
    if (!failed.empty())
        throw InputError(fmt::format("{} of {} scans failed or did not run, rows {}: see {}", failed.size(), states.size(),
                                     fmt::join(failed, ", "), (run.outDir / "summary.tsv").string()));
}

/// --jobs 1: the rows one after the other, in this process, the bar showing the scan's step.
void runHere(const BatchRun& run, std::vector<ScanState>& states, size_t& labelled)
{
    ProgressBar bar("batch");
    const size_t total = states.size();
    for (size_t row = 0; row < total; ++row) {
        const std::string& id = run.manifest.rows[row].id;
        bar.update(row, total, id);
        const StepProgress progress = [&](const std::string& step, size_t done, size_t steps, const std::string&) {
            bar.update(row, total, steps > 1 ? fmt::format("{}: {} {}/{}", id, step, done, steps) : fmt::format("{}: {}", id, step));
        };
        bool skipped = false;
        states[row] = runRow(run, row, progress, skipped);
        labelled += !skipped && states[row].status == ScanStatus::Done;
        bar.clear();
        reportRow(run, row, states[row], skipped);
        writeSummary(run, states);
    }
    bar.update(total, total, "");
}

/// Starts `vdbpaint batch ... --row R` for row @a row, its messages in OUTDIR/logs/row-R.log; it
/// ends with this process.
pid_t startRowProcess(const BatchRun& run, size_t row, int threads)
{
    const fs::path log = run.outDir / "logs" / fmt::format("row-{}.log", row);
    const std::string command =
        "exec " + shellQuote(fs::read_symlink("/proc/self/exe").string()) + " " + rowCommand(run, std::to_string(row), threads) + " >" + shellQuote(log.string()) + " 2>&1";
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGTERM);
        ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    if (pid < 0) throw InputError(fmt::format("row {}: cannot start a process for it", row));
    return pid;
}

/// --jobs N > 1: up to N rows at once, each in a process of its own (`--row`, as a Slurm task).
void runInProcesses(const BatchRun& run, std::vector<ScanState>& states, size_t& labelled, int threads)
{
    prepareOutputFolder(run.outDir / "logs");
    const int perJob = threads > 0 ? std::max(1, threads / run.args.jobs) : 0;
    std::map<pid_t, size_t> running;
    std::vector<size_t> queue;
    for (size_t row = 0; row < states.size(); ++row) {
        if (states[row].status == ScanStatus::Done || !run.manifest.rows[row].error.empty()) reportRow(run, row, states[row], true);
        else queue.push_back(row);
    }
    ProgressBar bar("batch");
    size_t finished = states.size() - queue.size();
    for (size_t next = 0; next < queue.size() || !running.empty();) {
        while (next < queue.size() && running.size() < size_t(run.args.jobs)) running.emplace(startRowProcess(run, queue[next], perJob), queue[next]), ++next;
        std::vector<std::string> ids;
        for (const auto& [pid, row] : running) ids.push_back(run.manifest.rows[row].id);
        bar.update(finished, states.size(), fmt::format("running {}", fmt::join(ids, ", ")));
        int status = 0;
        const pid_t pid = ::waitpid(-1, &status, 0);
        const auto it = running.find(pid);
        if (it == running.end()) continue;
        const size_t row = it->second;
        running.erase(it);
        ++finished;
        states[row] = scanState(run.manifest.rows[row], run.rowDir(row), run.key(row));
        if (states[row].status == ScanStatus::Pending) {
            states[row].status = ScanStatus::Failed;
            states[row].error = fmt::format("its process ended ({}) without a record; see {}", status, (run.outDir / "logs" / fmt::format("row-{}.log", row)).string());
        }
        labelled += states[row].status == ScanStatus::Done;
        bar.clear();
        reportRow(run, row, states[row], false);
        writeSummary(run, states);
    }
}

void runBatch(const BatchArgs& args)
{
    if (args.slurm.submit) return submitToSlurm(openRun(args));
    const BatchRun run = openRun(args);
    std::vector<ScanState> states = currentStates(run);
    size_t labelled = 0;
    if (args.gather) {
        writeSummary(run, states);
        for (size_t row = 0; row < states.size(); ++row)
            if (states[row].status != ScanStatus::Done) reportRow(run, row, states[row], false);
        return finish(run, states, 0);
    }
    const int threads = threadCount(args);
    if (args.row >= 0) {
        if (size_t(args.row) >= run.manifest.rows.size())
            throw InputError(fmt::format("--row {}: {} has rows 0 to {}", args.row, args.manifest, run.manifest.rows.size() - 1));
        const auto limit = limitThreads(threads);
        bool skipped = false;
        const ScanState state = runRow(run, size_t(args.row), {}, skipped);
        reportRow(run, size_t(args.row), state, skipped);
        if (state.status != ScanStatus::Done) throw InputError(fmt::format("row {}: {}", args.row, state.error));
        return;
    }
    if (args.jobs > 1) {
        runInProcesses(run, states, labelled, threads);
    } else {
        const auto limit = limitThreads(threads);
        runHere(run, states, labelled);
    }
    finish(run, states, labelled);
}

} // namespace

void addBatchCommand(CLI::App& app)
{
    auto args = std::make_shared<BatchArgs>();
    CLI::App* cmd = app.add_subcommand(
        "batch", "Label every scan of a manifest with a trained forest: import or fuse, predict, export, into OUTDIR/<id>/; "
                 "resumable (done scans are skipped), a failing scan does not stop the others, OUTDIR/summary.tsv per scan; "
                 "or submit it as a Slurm job array (--slurm)");
    cmd->add_option("MANIFEST", args->manifest,
                    "Tab-separated list of scans: a header 'id input [output] [classes] [voxel]', then one scan per line; input "
                    "is a PLY scan, a vdbpaint volume (.vdb) or an RGB-D sequence folder; relative paths against the manifest's folder")
        ->required();
    cmd->add_option("--model", args->model, "Forest file from vdbpaint train")->required()->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", args->output, "Output folder: <id>/ per scan (labels.vdb, dcc.vdb, mesh.ply, done.tsv), summary.tsv")->required();
    cmd->add_option("--export", args->exports,
                    "What each scan gets: labels (the predicted volume, labels.vdb), vdb (the DCC volume, dcc.vdb), mesh (mesh.ply)")
        ->delimiter(',')
        ->check(CLI::IsMember({"labels", "vdb", "mesh"}))
        ->capture_default_str();
    cmd->add_option("--iterations", args->iterations, "predict's mean-field iterations (0: forest only)")->check(nonNegative())->capture_default_str();
    CLI::Option* jobs = cmd->add_option("--jobs", args->jobs, "Scans at once, each in a process of its own (logs in OUTDIR/logs/)")
                            ->check(CLI::Range(1, 1024))
                            ->capture_default_str();
    cmd->add_option("--retry", args->retry, "Run a failing scan up to this many more times")->check(CLI::Range(0, 100))->capture_default_str();
    cmd->add_option("--threads", args->threads, "Worker threads in all (default: SLURM_CPUS_PER_TASK, else SLURM_CPUS_ON_NODE in a Slurm job, else all cores); with --slurm, each task's --cpus-per-task")->check(CLI::Range(1, 1024));
    CLI::Option* row = cmd->add_option("--row", args->row, "Run only this row (0 = the first scan), as a Slurm array task does")
                           ->check(CLI::NonNegativeNumber)
                           ->excludes(jobs);
    CLI::Option* gather = cmd->add_flag("--gather", args->gather, "Run nothing: write summary.tsv from the scans' records and list those not done (the Slurm gather job)")
                              ->excludes(row)
                              ->excludes(jobs);
    CLI::Option* slurm = cmd->add_flag("--slurm", args->slurm.submit,
                                       "Submit a Slurm job array, one task per row (vdbpaint batch ... --row $SLURM_ARRAY_TASK_ID), and a "
                                       "gather job after it (--dependency=afterany) that writes summary.tsv; scripts in OUTDIR/slurm/")
                             ->excludes(row)
                             ->excludes(gather)
                             ->excludes(jobs);
    cmd->add_option("--partition", args->slurm.partition, "Slurm partition")->needs(slurm);
    cmd->add_option("--time", args->slurm.time, "Slurm time limit of each task, e.g. 0:30:00")->needs(slurm);
    cmd->add_option("--max-running", args->slurm.maxRunning, "Array tasks running at once (--array=...%M; default: no limit)")
        ->check(CLI::Range(1, 100000))
        ->needs(slurm);
    cmd->add_flag("--dry-run", args->slurm.dryRun, "Print the scripts and sbatch commands instead of submitting")->needs(slurm);
    cmd->add_flag("--resubmit-failed", args->slurm.resubmitFailed, "Submit only the rows not done (failed, or ended without a record)")->needs(slurm);
    cmd->callback([args] {
        if (spdlog::get_level() == spdlog::level::info) spdlog::set_level(spdlog::level::warn); // the steps' notes; -v keeps them
        runBatch(*args);
    });
}

} // namespace vdbpaint::cli
