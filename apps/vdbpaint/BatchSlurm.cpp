// `vdbpaint batch --slurm`: a job array with one task per row, each running `vdbpaint batch
// --row $SLURM_ARRAY_TASK_ID` (the code path of a local run), and a gather job after it.
#include "Batch.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <cstdio>

namespace vdbpaint::cli {

namespace fs = std::filesystem;

namespace {

/// "0-4,7,9-10" for the sorted rows @a rows.
std::string arrayRanges(const std::vector<size_t>& rows)
{
    std::vector<std::string> ranges;
    for (size_t i = 0; i < rows.size();) {
        size_t j = i;
        while (j + 1 < rows.size() && rows[j + 1] == rows[j] + 1) ++j;
        ranges.push_back(i == j ? std::to_string(rows[i]) : fmt::format("{}-{}", rows[i], rows[j]));
        i = j + 1;
    }
    return fmt::format("{}", fmt::join(ranges, ","));
}

/// The rows to submit: every good row, or (--resubmit-failed) those not done.
std::vector<size_t> rowsToSubmit(const BatchRun& run)
{
    std::vector<size_t> rows;
    for (size_t row = 0; row < run.manifest.rows.size(); ++row) {
        if (!run.manifest.rows[row].error.empty()) continue; // reported already; it fails until the manifest is fixed
        if (run.args.slurm.resubmitFailed &&
            scanState(run.manifest.rows[row], run.rowDir(row), run.key(row)).status == ScanStatus::Done)
            continue;
        rows.push_back(row);
    }
    return rows;
}

/// The #SBATCH lines both jobs share, then @a name's own.
std::string scriptHead(const BatchRun& run, const std::string& name, const std::string& log)
{
    const SlurmArgs& s = run.args.slurm;
    std::string head = fmt::format("#!/bin/bash\n#SBATCH --job-name={}\n#SBATCH --output={}\n", name, log);
    if (!s.partition.empty()) head += fmt::format("#SBATCH --partition={}\n", s.partition);
    if (!s.time.empty()) head += fmt::format("#SBATCH --time={}\n", s.time);
    return head;
}

std::string arrayScript(const BatchRun& run, const std::vector<size_t>& rows, const std::string& exe)
{
    std::string script = scriptHead(run, "vdbpaint-batch", (run.outDir / "logs" / "row-%a.log").string());
    script += fmt::format("#SBATCH --array={}{}\n", arrayRanges(rows),
                          run.args.slurm.maxRunning > 0 ? fmt::format("%{}", run.args.slurm.maxRunning) : "");
    if (run.args.threads > 0) script += fmt::format("#SBATCH --cpus-per-task={}\n", run.args.threads);
    // Threads follow SLURM_CPUS_PER_TASK (batch reads it), so --threads is not repeated.
    script += fmt::format("exec {} {}\n", shellQuote(exe), rowCommand(run, "\"$SLURM_ARRAY_TASK_ID\"", 0));
    return script;
}

std::string gatherScript(const BatchRun& run, const std::string& exe)
{
    const BatchArgs& a = run.args;
    std::string script = scriptHead(run, "vdbpaint-gather", (run.outDir / "logs" / "gather.log").string());
    script += fmt::format("exec {} batch {} --model {} -o {} --export {} --iterations {} --gather\n", shellQuote(exe), shellQuote(a.manifest),
                          shellQuote(a.model), shellQuote(a.output), fmt::join(a.exports, ","), a.iterations);
    return script;
}

void writeScript(const fs::path& file, const std::string& text)
{
    writeFileAtomically(file, [&](std::ostream& out) { out << text; });
    fs::permissions(file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
}

/// Runs @a command (an sbatch), returns the job id it prints (--parsable: "id" or "id;cluster").
std::string submit(const std::string& command)
{
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (!pipe) throw InputError(fmt::format("cannot run '{}'", command));
    std::string out;
    char buffer[512];
    while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
    const int status = ::pclose(pipe);
    while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
    const std::string id = out.substr(0, out.find(';'));
    if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(fmt::format("'{}' failed: {}", command, out.empty() ? "no output (is Slurm's sbatch installed?)" : out));
    return id;
}

} // namespace

void submitToSlurm(const BatchRun& run)
{
    const std::vector<size_t> rows = rowsToSubmit(run);
    if (rows.empty()) {
        fmt::print("nothing to submit: every scan of {} is done{}\n", run.args.manifest,
                   run.manifest.errors().empty() ? "" : " (the bad rows above fail until the manifest is fixed)");
        return;
    }
    const fs::path dir = run.outDir / "slurm";
    prepareOutputFolder(dir);
    prepareOutputFolder(run.outDir / "logs");
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    writeScript(dir / "array.sbatch", arrayScript(run, rows, exe));
    writeScript(dir / "gather.sbatch", gatherScript(run, exe));
    const std::string arrayCommand = "sbatch --parsable " + shellQuote((dir / "array.sbatch").string());
    const auto gatherCommand = [&](const std::string& id) {
        return fmt::format("sbatch --parsable --dependency=afterany:{} {}", id, shellQuote((dir / "gather.sbatch").string()));
    };
    if (run.args.slurm.dryRun) {
        fmt::print("# {}\n{}\n# {}\n{}\n{}\n{}\n", (dir / "array.sbatch").string(), arrayScript(run, rows, exe), (dir / "gather.sbatch").string(),
                   gatherScript(run, exe), arrayCommand, gatherCommand("<array job id>"));
        return;
    }
    const std::string arrayId = submit(arrayCommand);
    const std::string gatherId = submit(gatherCommand(arrayId));
    fmt::print("submitted job array {} ({} tasks: rows {}) and gather job {}; summary: {}\n", arrayId, rows.size(), arrayRanges(rows),
               gatherId, (run.outDir / "summary.tsv").string());
}

} // namespace vdbpaint::cli
