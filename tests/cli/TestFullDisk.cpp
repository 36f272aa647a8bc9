// A write that fails part way (a full disk; here a file-size limit, `ulimit -f`) is an error naming
// the file, exits non-zero, and leaves the file it was to replace exactly as it was.
#include "../CliRunner.h"
#include "../TestData.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// Runs @a args once without a limit (which must write @a output), then again under a 16 KiB
/// file-size limit, which must fail naming @a output and keep the first run's file.
void expectFailedWriteKeepsTheFile(const fs::path& dir, const std::string& args, const std::string& output)
{
    SCOPED_TRACE(args);
    const CliResult first = runCli(dir, args, "first");
    ASSERT_EQ(first.rc, 0) << first.all();
    const std::string before = readText(dir / output);
    ASSERT_GT(before.size(), 32u * 1024) << output << " is too small to overflow the limit";
    const CliResult limited = runCliUnder("-f 16", dir, args, "limited");
    EXPECT_EQ(limited.rc, 1) << limited.all();
    EXPECT_NE(limited.err.find(output), std::string::npos) << limited.err;
    EXPECT_EQ(limited.err.find("internal error"), std::string::npos) << limited.err;
    EXPECT_TRUE(readText(dir / output) == before) << output << " changed";
    EXPECT_EQ(temporariesIn(dir), 0u);
}

} // namespace

TEST(CliFullDisk, EveryWriterKeepsThePreviousFile)
{
    TempDir tmp;
    ASSERT_EQ(runCli(tmp.path, "sample -o seq --frames 8 --size 160x120", "sample").rc, 0);
    expectFailedWriteKeepsTheFile(tmp.path, "fuse seq --labels --voxel 0.02 -o scene.vdb", "scene.vdb");
    ASSERT_EQ(runCli(tmp.path, "simulate-strokes scene.vdb --per-points 100 -o dabs.strokes", "dabs").rc, 0);
    expectFailedWriteKeepsTheFile(tmp.path, "label scene.vdb --strokes dabs.strokes -o labelled.vdb", "labelled.vdb");
    expectFailedWriteKeepsTheFile(tmp.path, "export labelled.vdb --vdb dcc.vdb", "dcc.vdb");
    expectFailedWriteKeepsTheFile(tmp.path, "export labelled.vdb --mesh mesh.ply", "mesh.ply");
}
