// `vdbpaint batch` end to end on small scans of the synthetic room and a tiny forest: bad rows
// named by file:line while the others run, the summary, resuming, kill -9 then a rerun, --jobs.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// A fused sample room (scene.vdb, with ground truth), its mesh (scan.ply), a truncated copy
/// (damaged.ply) and a tiny forest (m.forest), made once per process.
const fs::path& batchInputs()
{
    static const struct Inputs {
        fs::path dir = fs::temp_directory_path() / ("vdbpaint-batch-inputs-" + std::to_string(::getpid()));
        Inputs()
        {
            fs::create_directories(dir);
            for (const char* args : {"sample -o seq --frames 8 --size 160x120", "fuse seq --labels --voxel 0.05 -o scene.vdb",
                                     "simulate-strokes scene.vdb --per-points 100 -o dabs.strokes",
                                     "label scene.vdb --strokes dabs.strokes -o labelled.vdb",
                                     "train labelled.vdb --trees 2 --epochs 4 --per-class 200 --seed 3 -o m.forest",
                                     "export scene.vdb --mesh scan.ply"})
                EXPECT_EQ(runCli(dir, args, "inputs").rc, 0) << args;
            writeText(dir / "damaged.ply", readText(dir / "scan.ply").substr(0, 20000));
        }
        ~Inputs() { fs::remove_all(dir); }
    } in;
    return in.dir;
}

std::string batchInput(const char* name) { return quote(batchInputs() / name); }

/// The rows of summary.tsv by id (the first of an id): its cells (status, seconds, band_voxels, accuracy, label_checksum, classes, error).
std::map<std::string, std::vector<std::string>> summary(const fs::path& file)
{
    std::map<std::string, std::vector<std::string>> rows;
    std::istringstream in(readText(file));
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "id\tstatus\tseconds\tband_voxels\taccuracy\tlabel_checksum\tclasses\terror");
    while (std::getline(in, line)) {
        std::vector<std::string> cells{""};
        for (const char c : line) {
            if (c == '\t') cells.emplace_back();
            else cells.back().push_back(c);
        }
        EXPECT_EQ(cells.size(), 8u) << line;
        rows.emplace(cells[0], std::vector<std::string>(cells.begin() + 1, cells.end())); // a duplicate id: the first row's
    }
    return rows;
}

std::string batch(const std::string& manifest, const std::string& out, const std::string& more = "")
{
    return "batch " + manifest + " --model " + batchInput("m.forest") + " -o " + out + " --export labels --iterations 20 --threads 2 " + more;
}

size_t temporariesUnder(const fs::path& dir)
{
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.path().filename().string().find(".tmp-") != std::string::npos;
    return n;
}

} // namespace

TEST(BatchCli, BadRowsAreNamedByFileAndLineAndTheOtherRowsRun)
{
    TempDir tmp;
    writeText(tmp.path / "scans.tsv", "id\tinput\tvoxel\n"
                                      "room\t" + (batchInputs() / "scene.vdb").string() + "\t\n"
                                      "gone\tmissing.ply\t0.05\n"
                                      "room\t" + (batchInputs() / "scan.ply").string() + "\t0.05\n"
                                      "damaged\t" + (batchInputs() / "damaged.ply").string() + "\t0.05\n"
                                      "mesh\t" + (batchInputs() / "scan.ply").string() + "\t0.05\n");
    const CliResult r = runCli(tmp.path, batch("scans.tsv", "out"));
    EXPECT_EQ(r.rc, 1) << r.all();
    EXPECT_NE(r.err.find("scans.tsv:3: " + (tmp.path / "missing.ply").string() + ": no such file or folder"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("scans.tsv:4: duplicate id 'room' (first on line 2)"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("damaged: failed: " + (batchInputs() / "damaged.ply").string() + ": truncated data"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("3 of 5 scans failed or did not run, rows 1 (gone), 2 (room), 3 (damaged)"), std::string::npos) << r.err;
    const auto rows = summary(tmp.path / "out" / "summary.tsv");
    ASSERT_EQ(rows.size(), 4u);
    EXPECT_NE(readText(tmp.path / "out" / "summary.tsv").find("room\tfailed\t-\t-\t-\t-\t-\t" + (tmp.path / "scans.tsv").string() + ":4: duplicate id"),
              std::string::npos);
    for (const char* id : {"room", "mesh"}) {
        const std::vector<std::string>& row = rows.at(id);
        EXPECT_EQ(row[0], "done") << id;
        EXPECT_GT(std::stod(row[1]), 0.0);
        EXPECT_GT(std::stoull(row[2]), 1000u);
        EXPECT_EQ(row[4].rfind("label:", 0), 0u) << row[4];
        EXPECT_NE(row[5].find("floor="), std::string::npos) << row[5];
        EXPECT_TRUE(fs::exists(tmp.path / "out" / id / "labels.vdb"));
    }
    // The fused room has ground truth, the mesh import none.
    EXPECT_GT(std::stod(rows.at("room")[3]), 0.3);
    EXPECT_EQ(rows.at("mesh")[3], "-");
    EXPECT_EQ(rows.at("damaged")[0], "failed");
    EXPECT_NE(rows.at("damaged")[6].find("damaged.ply: truncated data"), std::string::npos);
    EXPECT_NE(rows.at("gone")[6].find("scans.tsv:3:"), std::string::npos);
    const Scene labelled = Scene::load(tmp.path / "out" / "mesh" / "labels.vdb");
    EXPECT_TRUE(labelled.label && labelled.forestLabel);
}

TEST(BatchCli, ARerunSkipsTheDoneScansAndRedoesAChangedOne)
{
    TempDir tmp;
    fs::copy_file(batchInputs() / "scene.vdb", tmp.path / "a.vdb");
    fs::copy_file(batchInputs() / "scene.vdb", tmp.path / "b.vdb");
    writeText(tmp.path / "scans.tsv", "id\tinput\na\ta.vdb\nb\tb.vdb\n");
    ASSERT_EQ(runCli(tmp.path, batch("scans.tsv", "out")).rc, 0);
    const std::string recordA = readText(tmp.path / "out" / "a" / "done.tsv");
    const auto first = summary(tmp.path / "out" / "summary.tsv");
    const CliResult again = runCli(tmp.path, batch("scans.tsv", "out"), "again");
    ASSERT_EQ(again.rc, 0) << again.all();
    EXPECT_NE(again.out.find("a: done earlier, skipped"), std::string::npos) << again.out;
    EXPECT_NE(again.out.find("b: done earlier, skipped"), std::string::npos) << again.out;
    EXPECT_NE(again.out.find("2 done (0 labelled now)"), std::string::npos) << again.out;
    EXPECT_EQ(summary(tmp.path / "out" / "summary.tsv"), first);
    // A changed input is labelled again; the other stays as it was. The time moves by an hour, so
    // a file system that keeps whole seconds (ext4 with small inodes) sees the change too.
    fs::last_write_time(tmp.path / "b.vdb", fs::last_write_time(tmp.path / "b.vdb") - std::chrono::hours(1));
    const CliResult changed = runCli(tmp.path, batch("scans.tsv", "out"), "changed");
    ASSERT_EQ(changed.rc, 0) << changed.all();
    EXPECT_NE(changed.out.find("a: done earlier, skipped"), std::string::npos) << changed.out;
    EXPECT_NE(changed.out.find("b: labelled in"), std::string::npos) << changed.out;
    EXPECT_EQ(readText(tmp.path / "out" / "a" / "done.tsv"), recordA);
    EXPECT_EQ(summary(tmp.path / "out" / "summary.tsv").at("b")[4], first.at("b")[4]) << "the same labels";
}

TEST(BatchCli, AKillDuringTheRunThenARerunCompletesEveryScanOnce)
{
    TempDir tmp;
    std::string manifest = "id\tinput\n";
    for (int i = 0; i < 6; ++i) manifest += "s" + std::to_string(i) + "\t" + (batchInputs() / "scene.vdb").string() + "\n";
    writeText(tmp.path / "scans.tsv", manifest);
    ASSERT_EQ(run("cd " + quote(tmp.path) + " && { " + quote(cliPath()) + " " + batch("scans.tsv", "out", "--export labels,vdb") +
                  " >killed.log 2>&1 & echo $! >batch.pid; }"),
              0);
    const pid_t pid = std::stoi(readText(tmp.path / "batch.pid"));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!fs::exists(tmp.path / "out" / "s0" / "done.tsv") && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_EQ(::kill(pid, SIGKILL), 0) << "the batch ended before the kill: " << readText(tmp.path / "killed.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const CliResult rerun = runCli(tmp.path, batch("scans.tsv", "out", "--export labels,vdb"), "rerun");
    ASSERT_EQ(rerun.rc, 0) << rerun.all();
    EXPECT_NE(rerun.out.find("s0: done earlier, skipped"), std::string::npos) << rerun.out;
    const auto rows = summary(tmp.path / "out" / "summary.tsv");
    ASSERT_EQ(rows.size(), 6u);
    for (const auto& [id, row] : rows) {
        EXPECT_EQ(row[0], "done") << id;
        EXPECT_EQ(row[4], rows.at("s0")[4]) << id << ": the same input, the same labels";
        EXPECT_TRUE(Scene::load(tmp.path / "out" / id / "labels.vdb").label) << id;
    }
    EXPECT_EQ(temporariesUnder(tmp.path / "out"), 0u);
}

TEST(BatchCli, JobsRunTheRowsInProcessesWithTheSameLabels)
{
    TempDir tmp;
    writeText(tmp.path / "scans.tsv", "id\tinput\tvoxel\nroom\t" + (batchInputs() / "scene.vdb").string() + "\t\nmesh\t" +
                                          (batchInputs() / "scan.ply").string() + "\t0.05\n");
    ASSERT_EQ(runCli(tmp.path, batch("scans.tsv", "one")).rc, 0);
    const CliResult jobs = runCli(tmp.path, batch("scans.tsv", "two", "--jobs 2"), "jobs");
    ASSERT_EQ(jobs.rc, 0) << jobs.all();
    EXPECT_TRUE(fs::exists(tmp.path / "two" / "logs" / "row-1.log"));
    const auto one = summary(tmp.path / "one" / "summary.tsv"), two = summary(tmp.path / "two" / "summary.tsv");
    for (const char* id : {"room", "mesh"}) EXPECT_EQ(one.at(id)[4], two.at(id)[4]) << id;
    // --slurm --dry-run prints the array and the gather job without a Slurm.
    const CliResult dry = runCli(tmp.path, batch("scans.tsv", "one", "--slurm --dry-run --max-running 3 --resubmit-failed"), "dry");
    ASSERT_EQ(dry.rc, 0) << dry.all();
    EXPECT_NE(dry.out.find("nothing to submit: every scan"), std::string::npos) << dry.out;
    const CliResult all = runCli(tmp.path, batch("scans.tsv", "two", "--slurm --dry-run --max-running 3 --time 0:10:00"), "all");
    ASSERT_EQ(all.rc, 0) << all.all();
    EXPECT_NE(all.out.find("#SBATCH --array=0-1%3"), std::string::npos) << all.out;
    EXPECT_NE(all.out.find("#SBATCH --time=0:10:00"), std::string::npos) << all.out;
    EXPECT_NE(all.out.find("--row \"$SLURM_ARRAY_TASK_ID\""), std::string::npos) << all.out;
    EXPECT_NE(all.out.find("--dependency=afterany:"), std::string::npos) << all.out;
}
