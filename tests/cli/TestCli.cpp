// End-to-end tests of the `vdbpaint` executable: exit status, messages, files written (and not written).
//
// Every run goes through runCli(), which caps what is kept of stderr at 64 KiB (and counts the rest),
// so a runaway error message cannot fill the disk.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {


fs::path redKitchen() { return sharedData() / "7scenes-redkitchen"; }

/// Copies frames first..last (inclusive) of redkitchen and its camera-intrinsics.txt into @a dir.
void copyRedKitchen(const fs::path& dir, int first = 0, int last = 5)
{
    fs::create_directories(dir);
    for (int i = first; i <= last; ++i) {
        char stem[32];
        std::snprintf(stem, sizeof stem, "frame-%06d", i);
        for (const char* part : {".color.jpg", ".depth.png", ".pose.txt"})
            fs::copy_file(redKitchen() / (std::string(stem) + part), dir / (std::string(stem) + part));
    }
    fs::copy_file(redKitchen() / "camera-intrinsics.txt", dir / "camera-intrinsics.txt");
}

void damageDepth(const fs::path& file)
{
    std::string garbage;
    uint32_t x = 12345;
    for (int i = 0; i < 4096; ++i) {
        x = x * 1664525u + 1013904223u;
        garbage.push_back(char(x >> 24));
    }
    writeText(file, garbage);
}

/// Files in @a dir whose name contains ".tmp-" (leftovers of an interrupted atomic write).
std::vector<std::string> temporaries(const fs::path& dir)
{
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().filename().string());
    return out;
}

/// The integer after "element <what> " in a PLY header, -1 if absent.
long plyCount(const std::string& ply, const std::string& what)
{
    std::smatch m;
    const std::string header = ply.substr(0, std::min<size_t>(ply.size(), 4096));
    if (!std::regex_search(header, m, std::regex("element " + what + " (\\d+)\n"))) return -1;
    return std::stol(m[1]);
}

} // namespace

// --------------------------------------------------------------------------------------------- help

namespace {

/// `vdbpaint ARGS` exits 0 and its output names every one of @a words.
void expectHelpNames(const std::string& args, std::initializer_list<const char*> words)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, args);
    EXPECT_EQ(r.rc, 0) << r.err;
    for (const char* word : words) EXPECT_NE(r.out.find(word), std::string::npos) << word << " missing from " << args << ":\n" << r.out;
}

} // namespace

TEST(CliHelp, TopLevelHelpListsSubcommands)
{
    expectHelpNames("--help", {"fuse", "info", "export", "render", "sample", "accuracy", "label", "train", "predict"});
}

TEST(CliHelp, FuseHelpListsOptions)
{
    expectHelpNames("fuse --help", {"--voxel", "--trunc", "--frames", "--strict", "--output", "--labels", "SEQ_DIR"});
}

TEST(CliHelp, ExportAndSampleHelpListTheirOptions)
{
    expectHelpNames("export --help", {"--vdb", "--mesh", "--mesh-per-class", "--mesh-color", "--compression"});
    expectHelpNames("sample --help", {"--orbit-radius-scale", "--orbit-height-offset", "--orbit-phase", "--frames"});
}

TEST(CliHelp, NoSubcommandIsAnError)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, "");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.all().find("subcommand is required"), std::string::npos) << r.all();
}

// ----------------------------------------------------------------------------- fuse/info/export/render

TEST(CliPipeline, FuseInfoExportRenderOnSixRedKitchenFrames)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");

    const CliResult fuse = runCli(tmp.path, "fuse seq --voxel 0.01 -o scene.vdb", "fuse");
    ASSERT_EQ(fuse.rc, 0) << fuse.all();
    ASSERT_TRUE(fs::is_regular_file(tmp.path / "scene.vdb"));
    const std::string last = fuse.lastLine();
    EXPECT_NE(last.find("fused 6 frames (0 skipped)"), std::string::npos) << last;
    EXPECT_NE(last.find("active voxels"), std::string::npos) << last;
    EXPECT_NE(last.find("ms/frame"), std::string::npos) << last;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(last, m, std::regex(R"(\), (\d+) active voxels)"))) << last;
    EXPECT_GT(std::stoll(m[1]), 100000) << "6 kitchen frames at 1 cm cover far more voxels";
    EXPECT_TRUE(temporaries(tmp.path).empty());

    const CliResult info = runCli(tmp.path, "info scene.vdb", "info");
    ASSERT_EQ(info.rc, 0) << info.all();
    for (const char* grid : {"grid 'sdf'", "grid 'weight'", "grid 'color'"})
        EXPECT_NE(info.out.find(grid), std::string::npos) << grid << " not in:\n" << info.out;
    EXPECT_NE(info.out.find("level set"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find("voxel 0.01 m"), std::string::npos) << info.out;

    const CliResult exp = runCli(tmp.path, "export scene.vdb --vdb dcc.vdb --mesh m.ply", "export");
    ASSERT_EQ(exp.rc, 0) << exp.all();
    ASSERT_TRUE(fs::is_regular_file(tmp.path / "dcc.vdb"));
    ASSERT_TRUE(fs::is_regular_file(tmp.path / "m.ply"));
    const std::string ply = readText(tmp.path / "m.ply");
    EXPECT_EQ(ply.compare(0, 4, "ply\n"), 0);
    EXPECT_NE(ply.find("format binary_little_endian 1.0"), std::string::npos);
    EXPECT_NE(ply.find("end_header\n"), std::string::npos);
    EXPECT_GT(plyCount(ply, "vertex"), 1000);
    EXPECT_GT(plyCount(ply, "face"), 1000);
    const CliResult dccInfo = runCli(tmp.path, "info dcc.vdb", "dccinfo");
    ASSERT_EQ(dccInfo.rc, 0) << dccInfo.all();
    for (const char* grid : {"grid 'surface'", "grid 'density'", "grid 'color'", "grid 'label'"})
        EXPECT_NE(dccInfo.out.find(grid), std::string::npos) << grid << " not in:\n" << dccInfo.out;
    EXPECT_NE(dccInfo.out.find("fog volume"), std::string::npos) << dccInfo.out;
    EXPECT_EQ(dccInfo.out.find("grid 'sdf'"), std::string::npos) << "the DCC file names the surface 'surface'";
    // The fog is a shell inside the surface, not a flood-filled interior reaching the grid's far corners.
    const auto activeVoxelsOf = [&](const std::string& grid) -> long long {
        std::smatch g;
        if (!std::regex_search(dccInfo.out, g, std::regex("grid '" + grid + "': [^\n]*?, (\\d+) active voxels"))) return -1;
        return std::stoll(g[1]);
    };
    EXPECT_GT(activeVoxelsOf("density"), 0) << dccInfo.out;
    EXPECT_LE(activeVoxelsOf("density"), activeVoxelsOf("surface")) << dccInfo.out;

    const CliResult render = runCli(tmp.path,
                                    "render scene.vdb --pose seq/frame-000003.pose.txt -o view.png --depth d.exr "
                                    "--normals n.png --size 160x120 --intrinsics 146.25,146.25,80,60",
                                    "render");
    ASSERT_EQ(render.rc, 0) << render.all();
    ASSERT_TRUE(std::regex_search(render.out, m, std::regex(R"(rendered 160x120: (\d+) pixels see the surface)")))
        << render.out;
    const long surfacePixels = std::stol(m[1]);
    EXPECT_GT(surfacePixels, 0);
    EXPECT_LE(surfacePixels, 160 * 120);
    // Frame 3 lies inside the fused frames 0-5: most of its view is reconstructed.
    EXPECT_GT(surfacePixels, 160 * 120 / 2);

    const cv::Mat view = cv::imread((tmp.path / "view.png").string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(view.empty());
    EXPECT_EQ(view.cols, 160);
    EXPECT_EQ(view.rows, 120);
    cv::Mat gray;
    cv::cvtColor(view, gray, cv::COLOR_BGR2GRAY);
    const int lit = cv::countNonZero(gray);
    EXPECT_GT(lit, 0) << "view.png is all black";
    EXPECT_GT(lit, surfacePixels / 2) << "most surface pixels should have a non-black colour";

    const cv::Mat normals = cv::imread((tmp.path / "n.png").string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(normals.empty());
    EXPECT_EQ(normals.size(), cv::Size(160, 120));
    cv::cvtColor(normals, gray, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(gray), 0);

    const std::string exr = readText(tmp.path / "d.exr");
    ASSERT_GE(exr.size(), 4u);
    EXPECT_EQ(exr.compare(0, 4, std::string("\x76\x2f\x31\x01", 4)), 0) << "d.exr lacks the OpenEXR magic number";
    EXPECT_TRUE(temporaries(tmp.path).empty());
}

// --------------------------------------------------------------------------------------- damaged frames

TEST(CliDamagedFrame, UnreadableDepthIsSkippedAndNamed)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    damageDepth(tmp.path / "seq" / "frame-000002.depth.png");

    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 -o s.vdb");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.lastLine().find("fused 5 frames (1 skipped)"), std::string::npos) << r.lastLine();
    EXPECT_NE(r.all().find("frame-000002.depth.png"), std::string::npos) << r.all();
    EXPECT_EQ(r.all().find("frame-000001.depth.png"), std::string::npos) << "only the damaged frame is named";
    EXPECT_TRUE(fs::is_regular_file(tmp.path / "s.vdb"));
}

// The brief: diagnostics belong on stderr, so stdout carries only the result line(s).
TEST(CliDamagedFrame, SkipWarningGoesToStderr)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    damageDepth(tmp.path / "seq" / "frame-000002.depth.png");

    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 -o s.vdb");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.err.find("frame-000002.depth.png"), std::string::npos)
        << "stderr does not name the skipped frame.\nstderr:\n" << r.err << "\nstdout:\n" << r.out;
}

TEST(CliDamagedFrame, StrictStopsNamesTheFileAndWritesNothing)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    damageDepth(tmp.path / "seq" / "frame-000002.depth.png");

    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 --strict -o s.vdb");
    EXPECT_NE(r.rc, 0) << r.all();
    EXPECT_NE(r.err.find("frame-000002.depth.png"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "s.vdb"));
    EXPECT_TRUE(temporaries(tmp.path).empty());
    EXPECT_EQ(r.out.find("fused "), std::string::npos) << r.out;
}

TEST(CliDamagedFrame, NonFinitePoseIsSkippedAndNamed)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    writeText(tmp.path / "seq" / "frame-000004.pose.txt",
              "nan nan nan nan\nnan nan nan nan\nnan nan nan nan\n0 0 0 1\n");

    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 -o s.vdb", "lenient");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.lastLine().find("fused 5 frames (1 skipped)"), std::string::npos) << r.lastLine();
    EXPECT_NE(r.all().find("frame-000004.pose.txt"), std::string::npos) << r.all();
    EXPECT_TRUE(fs::is_regular_file(tmp.path / "s.vdb"));

    const CliResult strict = runCli(tmp.path, "fuse seq --voxel 0.01 --strict -o strict.vdb", "strict");
    EXPECT_NE(strict.rc, 0) << strict.all();
    EXPECT_NE(strict.err.find("frame-000004.pose.txt"), std::string::npos) << strict.err;
    EXPECT_FALSE(fs::exists(tmp.path / "strict.vdb"));
}

TEST(CliDamagedFrame, AllFramesDamagedIsAnError)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq", 0, 1);
    damageDepth(tmp.path / "seq" / "frame-000000.depth.png");
    damageDepth(tmp.path / "seq" / "frame-000001.depth.png");

    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 -o s.vdb");
    EXPECT_NE(r.rc, 0) << r.all();
    EXPECT_NE(r.err.find("no frame could be fused"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "s.vdb"));
}

// ------------------------------------------------------------------------------------------ bad input

TEST(CliErrors, MissingFolderIsNamedAndNothingWritten)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, "fuse no-such-sequence --voxel 0.01 -o s.vdb");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("no-such-sequence"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "s.vdb"));
    EXPECT_TRUE(temporaries(tmp.path).empty());
}

TEST(CliErrors, InfoOnTextFileNamesIt)
{
    TempDir tmp;
    writeText(tmp.path / "notavdb.txt", "this is not a volume\n");
    const CliResult r = runCli(tmp.path, "info notavdb.txt");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("notavdb.txt"), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("grid '"), std::string::npos) << r.out;
}

TEST(CliErrors, InfoOnMissingFileNamesIt)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, "info missing.vdb");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("missing.vdb"), std::string::npos) << r.err;
}

namespace {

/// Fuses frames 0-5 at 2 cm into @a dir/scene.vdb and writes its first half to @a dir/truncated.vdb.
void writeTruncatedScene(const fs::path& dir)
{
    copyRedKitchen(dir / "seq");
    const CliResult fuse = runCli(dir, "fuse seq --voxel 0.02 -o scene.vdb", "fuse");
    ASSERT_EQ(fuse.rc, 0) << fuse.all();
    const std::string bytes = readText(dir / "scene.vdb");
    ASSERT_GT(bytes.size(), 1000u);
    writeText(dir / "truncated.vdb", bytes.substr(0, bytes.size() / 2));
}

} // namespace

// Reading a truncated .vdb can make OpenVDB allocate a string of garbage length (seen: up to 4 GiB
// of spaces in the message, 12 GiB resident), so these runs are capped at 4 GiB of address space.
#if defined(__SANITIZE_ADDRESS__)
constexpr long kTruncatedMemoryLimitKiB = 0; // AddressSanitizer reserves terabytes of address space
#else
constexpr long kTruncatedMemoryLimitKiB = 4L * 1024 * 1024;
#endif

TEST(CliErrors, ExportOfTruncatedVdbFailsNamesItAndWritesNothing)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    writeTruncatedScene(tmp.path);
    if (HasFatalFailure()) return;

    const CliResult r = runCli(tmp.path, "export truncated.vdb --vdb dcc.vdb --mesh m.ply", "export", kTruncatedMemoryLimitKiB);
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.rc, 2) << "a damaged input is a user error (1), not an internal error";
    EXPECT_NE(r.err.find("truncated.vdb"), std::string::npos) << r.err.substr(0, 300);
    EXPECT_FALSE(fs::exists(tmp.path / "dcc.vdb"));
    EXPECT_FALSE(fs::exists(tmp.path / "m.ply"));
    EXPECT_TRUE(temporaries(tmp.path).empty());
}

// An error message is one readable line, whatever the damage. The length OpenVDB reads past the
// end of a truncated file is uninitialised memory, so the runaway message appears only in some
// runs (about 1 in 2 without a memory cap, 1 in 8 under it): several tries.
TEST(CliErrors, TruncatedVdbErrorMessageIsShort)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    writeTruncatedScene(tmp.path);
    if (HasFatalFailure()) return;

    int runaway = 0;
    for (int attempt = 0; attempt < 8; ++attempt) {
        const char* cmd = attempt % 2 ? "export truncated.vdb --vdb dcc.vdb" : "info truncated.vdb";
        const CliResult r = runCli(tmp.path, cmd, "try", kTruncatedMemoryLimitKiB);
        EXPECT_NE(r.rc, 0) << cmd;
        if (r.err.size() >= 1024) {
            ++runaway;
            ADD_FAILURE() << "vdbpaint " << cmd << ": stderr is " << (r.errCapped() ? "at least " : "") << r.err.size()
                          << " bytes (exit " << r.rc << "), starting: " << r.err.substr(0, 120);
        }
    }
    std::printf("[ truncated ] %d of 8 runs printed a runaway error message\n", runaway);
}

TEST(CliErrors, ReversedFrameRangeMentionsFrames)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    const CliResult r = runCli(tmp.path, "fuse seq --voxel 0.01 --frames 5:2 -o s.vdb");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("--frames"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "s.vdb"));
}

TEST(CliErrors, MalformedFrameRangesMentionFrames)
{
    TempDir tmp;
    // Checked before the sequence is opened, so no data is needed.
    for (const char* frames : {"abc", "1:2:0", "-1:4", "1:2:3:4", "3"}) {
        const CliResult r = runCli(tmp.path, std::string("fuse . --frames '") + frames + "' -o s.vdb");
        EXPECT_NE(r.rc, 0) << frames;
        EXPECT_NE(r.err.find("--frames"), std::string::npos) << frames << ": " << r.err;
        EXPECT_FALSE(fs::exists(tmp.path / "s.vdb")) << frames;
    }
}

TEST(CliErrors, FailedStrictRunLeavesExistingOutputIntact)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    const CliResult first = runCli(tmp.path, "fuse seq --voxel 0.02 -o scene.vdb", "first");
    ASSERT_EQ(first.rc, 0) << first.all();
    const std::string before = readText(tmp.path / "scene.vdb");
    ASSERT_GT(before.size(), 1000u);

    damageDepth(tmp.path / "seq" / "frame-000003.depth.png");
    const CliResult second = runCli(tmp.path, "fuse seq --voxel 0.01 --strict -o scene.vdb", "second");
    EXPECT_NE(second.rc, 0) << second.all();
    EXPECT_NE(second.err.find("frame-000003.depth.png"), std::string::npos) << second.err;
    EXPECT_TRUE(readText(tmp.path / "scene.vdb") == before) << "scene.vdb was modified by the failed run";
    EXPECT_TRUE(temporaries(tmp.path).empty());
}

TEST(CliErrors, RenderWithoutAnyOutputIsAnError)
{
    TempDir tmp;
    writeText(tmp.path / "pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    const CliResult r = runCli(tmp.path, "render whatever.vdb --pose pose.txt");
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.err.find("-o"), std::string::npos) << r.err;
}

// ------------------------------------------------------------------------------- synthetic sample scene

TEST(CliSample, SampleFuseExportPipeline)
{
    TempDir tmp;
    const CliResult sample = runCli(tmp.path, "sample -o room --frames 4 --size 160x120", "sample");
    ASSERT_EQ(sample.rc, 0) << sample.all();
    for (int i = 0; i < 4; ++i) {
        char stem[32];
        std::snprintf(stem, sizeof stem, "room/frame-%06d", i);
        EXPECT_TRUE(fs::is_regular_file(tmp.path / (std::string(stem) + ".depth.png"))) << stem;
        EXPECT_TRUE(fs::is_regular_file(tmp.path / (std::string(stem) + ".color.png"))) << stem;
        EXPECT_TRUE(fs::is_regular_file(tmp.path / (std::string(stem) + ".pose.txt"))) << stem;
    }
    EXPECT_FALSE(fs::exists(tmp.path / "room" / "frame-000004.depth.png")) << "--frames 4 writes exactly 4 frames";
    EXPECT_TRUE(fs::is_regular_file(tmp.path / "room" / "camera-intrinsics.txt"));
    const cv::Mat depth = cv::imread((tmp.path / "room" / "frame-000000.depth.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(depth.empty());
    EXPECT_EQ(depth.type(), CV_16UC1);
    EXPECT_EQ(depth.size(), cv::Size(160, 120));
    EXPECT_GT(cv::countNonZero(depth), 160 * 120 / 2);

    const CliResult fuse = runCli(tmp.path, "fuse room --voxel 0.02 -o s.vdb", "fuse");
    ASSERT_EQ(fuse.rc, 0) << fuse.all();
    EXPECT_NE(fuse.lastLine().find("fused 4 frames (0 skipped)"), std::string::npos) << fuse.lastLine();

    const CliResult exp = runCli(tmp.path, "export s.vdb --vdb dcc.vdb --mesh m.ply", "export");
    ASSERT_EQ(exp.rc, 0) << exp.all();
    EXPECT_TRUE(fs::is_regular_file(tmp.path / "dcc.vdb"));
    const std::string ply = readText(tmp.path / "m.ply");
    EXPECT_EQ(ply.compare(0, 4, "ply\n"), 0);
    EXPECT_GT(plyCount(ply, "vertex"), 1000);
    EXPECT_GT(plyCount(ply, "face"), 1000);

    // The fused room agrees with the depth it was made of to well within a voxel.
    const CliResult acc = runCli(tmp.path, "accuracy s.vdb room", "accuracy");
    ASSERT_EQ(acc.rc, 0) << acc.all();
    std::smatch m;
    ASSERT_TRUE(std::regex_search(acc.out, m,
                                  std::regex(R"(grid surface: (\d+) depth points, ([0-9.]+)% in band, median \|distance\| ([0-9.]+) mm)")))
        << acc.out;
    std::printf("[ sample  ] accuracy of the 4-frame room at 2 cm: %s points, %s%% in band, median %s mm\n",
                m[1].str().c_str(), m[2].str().c_str(), m[3].str().c_str());
    EXPECT_GT(std::stol(m[1]), 4 * 160 * 120 / 2);
    EXPECT_GT(std::stod(m[2]), 80.0); // measured 88.7%
    EXPECT_LT(std::stod(m[3]), 10.0); // measured 4.05 mm
}

// -------------------------------------------------------------------------------------------- determinism

namespace {

/// Voxel-by-voxel equality of two grids of the same type: topology, active values, background.
template <class GridT>
void expectSameGrid(const openvdb::GridBase::Ptr& a, const openvdb::GridBase::Ptr& b, const std::string& name)
{
    ASSERT_TRUE(a && b) << name;
    const auto ga = openvdb::gridPtrCast<GridT>(a), gb = openvdb::gridPtrCast<GridT>(b);
    ASSERT_TRUE(ga && gb) << name << ": wrong type";
    EXPECT_EQ(ga->activeVoxelCount(), gb->activeVoxelCount()) << name;
    EXPECT_TRUE(ga->tree().hasSameTopology(gb->tree())) << name;
    EXPECT_EQ(ga->background(), gb->background()) << name;
    auto acc = gb->getConstAccessor();
    size_t differ = 0;
    for (auto it = ga->cbeginValueOn(); it; ++it)
        if (!acc.isValueOn(it.getCoord()) || acc.getValue(it.getCoord()) != *it) ++differ;
    EXPECT_EQ(differ, 0u) << name << ": voxels that differ";
}

void expectSameScene(const fs::path& a, const fs::path& b)
{
    const openvdb::GridPtrVecPtr ga = readVdb(a), gb = readVdb(b);
    ASSERT_EQ(ga->size(), gb->size());
    const auto find = [](const openvdb::GridPtrVecPtr& grids, const std::string& name) -> openvdb::GridBase::Ptr {
        for (const auto& g : *grids)
            if (g->getName() == name) return g;
        return nullptr;
    };
    expectSameGrid<openvdb::FloatGrid>(find(ga, "sdf"), find(gb, "sdf"), "sdf");
    expectSameGrid<openvdb::FloatGrid>(find(ga, "weight"), find(gb, "weight"), "weight");
    expectSameGrid<openvdb::Vec3fGrid>(find(ga, "color"), find(gb, "color"), "color");
}

/// Byte offsets where @a a and @a b differ (sizes must match).
std::vector<size_t> differingBytes(const std::string& a, const std::string& b)
{
    std::vector<size_t> out;
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
        if (a[i] != b[i]) out.push_back(i);
    return out;
}

} // namespace

// Two fusions of the same frames give the same file, except the random UUID OpenVDB writes into
// every file header (36 characters after magic, version and the grid-offsets flag: bytes 21-56).
TEST(CliDeterminism, SameFramesGiveSameVolume)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchen(tmp.path / "seq");
    const CliResult a = runCli(tmp.path, "fuse seq --voxel 0.01 -o a.vdb", "a");
    const CliResult b = runCli(tmp.path, "fuse seq --voxel 0.01 -o b.vdb", "b");
    const CliResult c = runCli(tmp.path, "fuse seq --voxel 0.01 --threads 1 -o c.vdb", "c");
    ASSERT_EQ(a.rc, 0) << a.all();
    ASSERT_EQ(b.rc, 0) << b.all();
    ASSERT_EQ(c.rc, 0) << c.all();

    const std::string fa = readText(tmp.path / "a.vdb");
    for (const char* other : {"b.vdb", "c.vdb"}) {
        const std::string fo = readText(tmp.path / other);
        ASSERT_EQ(fa.size(), fo.size()) << other;
        const std::vector<size_t> diff = differingBytes(fa, fo);
        std::printf("[ determinism ] a.vdb vs %s: %zu of %zu bytes differ", other, diff.size(), fa.size());
        if (!diff.empty()) std::printf(", at offsets %zu..%zu", diff.front(), diff.back());
        std::printf("\n");
        for (size_t i : diff) {
            EXPECT_GE(i, 21u) << other << ": byte " << i << " differs outside the header UUID";
            EXPECT_LT(i, 57u) << other << ": byte " << i << " differs outside the header UUID";
            if (i < 21 || i >= 57) break;
        }
        expectSameScene(tmp.path / "a.vdb", tmp.path / other);
    }
}
