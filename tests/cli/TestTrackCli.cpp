// fuse --track and trajectory-error on a sequence rendered from the built-in room (vdbpaint
// sample) with its poses removed: the tracked trajectory against the rendered one, lost and
// empty frames, --strict.
#include "../CliRunner.h"
#include "../track/TrackFixtures.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fmt/format.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

// The tests fuse the first 24 frames of kTrackingSample.
constexpr const char* kFuse = "fuse seq --frames 0:24 --voxel 0.01";

/// Renders the sample into @a dir/seq and writes its rendered poses of frames 0-23 to @a dir/gt.txt.
void makeSequence(const fs::path& dir)
{
    ASSERT_EQ(runCli(dir, kTrackingSample, "sample").rc, 0);
    const CliResult gt = runCli(dir, std::string(kFuse) + " -o gt.vdb --poses-out gt.txt", "gt");
    ASSERT_EQ(gt.rc, 0) << gt.all();
}

} // namespace

TEST(TrackCli, TrackedTrajectoryOfTheSampleMatchesTheRenderedOne)
{
    TempDir tmp;
    makeSequence(tmp.path);
    removePoses(tmp.path / "seq");
    const CliResult r = runCli(tmp.path, std::string(kFuse) + " -o tracked.vdb --poses-out tracked.txt", "track");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.err.find("no camera poses: tracking the camera"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("tracked 24 frames: 0 lost"), std::string::npos) << r.out;
    const Trajectory tracked = readTumTrajectory(tmp.path / "tracked.txt");
    const Trajectory rendered = readTumTrajectory(tmp.path / "gt.txt");
    ASSERT_EQ(tracked.size(), 24u);
    EXPECT_EQ(tracked.back().time, 23.0);
    const PoseDifference d = largestDifference(tracked, rendered);
    EXPECT_LT(d.metres, 0.01);
    EXPECT_LT(d.degrees, 1.0);

    const CliResult ate = runCli(tmp.path, "trajectory-error tracked.txt gt.txt --delta 5", "ate");
    ASSERT_EQ(ate.rc, 0) << ate.all();
    EXPECT_NE(ate.out.find("matched 24 of 24"), std::string::npos) << ate.out;
    EXPECT_NE(ate.out.find("ATE: RMSE 0."), std::string::npos) << ate.out; // below 1 cm
}

TEST(TrackCli, TrackingIsDeterministicWhateverTheThreadCount)
{
    TempDir tmp;
    ASSERT_EQ(runCli(tmp.path, kTrackingSample, "sample").rc, 0);
    ASSERT_EQ(runCli(tmp.path, std::string(kFuse) + " --track -o a.vdb --poses-out a.txt", "a").rc, 0);
    ASSERT_EQ(runCli(tmp.path, std::string(kFuse) + " --track --threads 1 -o b.vdb --poses-out b.txt", "b").rc, 0);
    EXPECT_EQ(readText(tmp.path / "a.txt"), readText(tmp.path / "b.txt"));
    // With poses, --track starts at the first frame's pose: the trajectory is in the sequence's world.
    const Trajectory tracked = readTumTrajectory(tmp.path / "a.txt");
    ASSERT_EQ(runCli(tmp.path, std::string(kFuse) + " -o gt.vdb --poses-out gt.txt", "gt").rc, 0);
    const Trajectory rendered = readTumTrajectory(tmp.path / "gt.txt");
    ASSERT_EQ(tracked.size(), rendered.size());
    EXPECT_TRUE(tracked.front().cameraToWorld.isApprox(rendered.front().cameraToWorld, 1e-6));
    EXPECT_LT(largestDifference(tracked, rendered).metres, 0.01);
}

TEST(TrackCli, EmptyAndUntrackableFramesAreCountedWarningsAndStrictErrors)
{
    TempDir tmp;
    makeSequence(tmp.path);
    const fs::path seq = tmp.path / "seq";
    removePoses(seq);
    // The sequence starts with an empty frame; frame 10 sees a wall that is not in the model.
    writeDepth(seq / "frame-000000.depth.png", cv::Mat::zeros(120, 160, CV_16UC1));
    writeDepth(seq / "frame-000010.depth.png", cv::Mat(120, 160, CV_16UC1, cv::Scalar(600)));
    const CliResult r = runCli(tmp.path, std::string(kFuse) + " -o t.vdb --poses-out t.txt", "track");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.out.find("tracked 22 frames: 1 lost, 1 without valid depth"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("seq/frame-000000.depth.png: no valid depth"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("seq/frame-000010.depth.png: tracking lost"), std::string::npos) << r.err;
    const Trajectory tracked = readTumTrajectory(tmp.path / "t.txt");
    ASSERT_EQ(tracked.size(), 22u);
    EXPECT_EQ(tracked.front().time, 1.0);
    // Frame 1 started the model; after the lost frame tracking goes on from the last good pose.
    Trajectory rendered = readTumTrajectory(tmp.path / "gt.txt");
    rendered.erase(rendered.begin());
    const PoseDifference d = largestDifference(tracked, rendered);
    EXPECT_LT(d.metres, 0.01);
    EXPECT_LT(d.degrees, 1.0);

    const auto expectStrictFailureNaming = [&](const std::string& file) {
        const CliResult strict = runCli(tmp.path, std::string(kFuse) + " --strict -o s.vdb --poses-out s.txt", "strict");
        EXPECT_NE(strict.rc, 0);
        EXPECT_NE(strict.err.find(file), std::string::npos) << strict.err;
        EXPECT_NE(strict.err.find("--strict"), std::string::npos) << strict.err;
        EXPECT_FALSE(fs::exists(tmp.path / "s.vdb"));
        EXPECT_FALSE(fs::exists(tmp.path / "s.txt"));
    };
    expectStrictFailureNaming("seq/frame-000000.depth.png");
    fs::copy_file(seq / "frame-000001.depth.png", seq / "frame-000000.depth.png", fs::copy_options::overwrite_existing);
    expectStrictFailureNaming("seq/frame-000010.depth.png");
}

TEST(TrackCli, TrajectoryErrorRejectsBadFilesNamingThem)
{
    TempDir tmp;
    writeText(tmp.path / "good.txt", "0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
    writeText(tmp.path / "bad.txt", "0 0 0 0 0 0 0 1\n1 1 0 zero 0 0 0 1\n");
    const CliResult bad = runCli(tmp.path, "trajectory-error bad.txt good.txt");
    EXPECT_EQ(bad.rc, 1);
    EXPECT_NE(bad.err.find("bad.txt:2:"), std::string::npos) << bad.err;
    writeText(tmp.path / "far.txt", "10 0 0 0 0 0 0 1\n11 1 0 0 0 0 0 1\n12 2 0 0 0 0 0 1\n");
    const CliResult unmatched = runCli(tmp.path, "trajectory-error far.txt good.txt");
    EXPECT_EQ(unmatched.rc, 1);
    EXPECT_NE(unmatched.err.find("only 0 of 3"), std::string::npos) << unmatched.err;
    const CliResult same = runCli(tmp.path, "trajectory-error good.txt good.txt");
    ASSERT_EQ(same.rc, 0) << same.all();
    EXPECT_NE(same.out.find("ATE: RMSE 0.00 cm"), std::string::npos) << same.out;
}

TEST(TrackCli, PosesOutAFolderWritesTheSevenScenesLayout)
{
    TempDir tmp;
    ASSERT_EQ(runCli(tmp.path, "sample -o seq --frames 8 --size 160x120", "sample").rc, 0);
    const CliResult r = runCli(tmp.path, "fuse seq --frames 0:8:2 --voxel 0.02 -o a.vdb --poses-out poses/", "fuse");
    ASSERT_EQ(r.rc, 0) << r.all();
    for (int i = 0; i < 8; ++i) {
        const std::string name = fmt::format("frame-{:06d}.pose.txt", i);
        ASSERT_EQ(fs::exists(tmp.path / "poses" / name), i % 2 == 0) << name << " (frame indices name the files)";
        if (i % 2) continue;
        const Pose written = readPoseFile(tmp.path / "poses" / name), original = readPoseFile(tmp.path / "seq" / name);
        EXPECT_TRUE(written.matrix().isApprox(original.matrix(), 1e-8)) << name;
    }
}

TEST(TrackCli, PhotometricOptionErrorsNameTheOption)
{
    TempDir tmp;
    // Checked before the sequence is opened, so no sequence is needed.
    for (const std::string bad : {"--track-photometric -0.5", "--track-photometric heavy",
                                  "--track-photometric-reference elsewhere", "--tracker opencv-colour"}) {
        const CliResult r = runCli(tmp.path, "fuse . --track -o s.vdb " + bad);
        EXPECT_NE(r.rc, 0) << bad;
        EXPECT_NE(r.err.find(bad.substr(0, bad.find(' '))), std::string::npos) << bad << ": " << r.err;
        EXPECT_FALSE(fs::exists(tmp.path / "s.vdb")) << bad;
    }
}

TEST(TrackCli, PhotometricTrackingOfTheSampleIsDeterministicAndMatchesTheRenderedOne)
{
    TempDir tmp;
    makeSequence(tmp.path);
    const std::string fuse = std::string(kFuse) + " --track --track-photometric 0.3 --track-photometric-reference ";
    for (const std::string reference : {"frame", "model"}) {
        const CliResult a = runCli(tmp.path, fuse + reference + " -o a.vdb --poses-out a.txt", "a-" + reference);
        ASSERT_EQ(a.rc, 0) << a.all();
        EXPECT_NE(a.out.find("tracked 24 frames: 0 lost"), std::string::npos) << a.out;
        const CliResult b = runCli(tmp.path, fuse + reference + " --threads 1 -o b.vdb --poses-out b.txt", "b-" + reference);
        ASSERT_EQ(b.rc, 0) << b.all();
        EXPECT_EQ(readText(tmp.path / "a.txt"), readText(tmp.path / "b.txt")) << reference;
        // Against the last frame the term drifts (1.6 degrees after 24 frames, docs/performance.md):
        // only the model's colour is held to the depth-only tracker's bounds.
        if (reference == "model") {
            const PoseDifference d = largestDifference(readTumTrajectory(tmp.path / "a.txt"), readTumTrajectory(tmp.path / "gt.txt"));
            EXPECT_LT(d.metres, 0.01);
            EXPECT_LT(d.degrees, 1.0);
        }
    }
    const CliResult rgbd = runCli(tmp.path, std::string(kFuse) + " --track --tracker opencv-rgbd -o c.vdb", "rgbd");
    ASSERT_EQ(rgbd.rc, 0) << rgbd.all();
    EXPECT_NE(rgbd.out.find("tracked 24 frames:"), std::string::npos) << rgbd.out;
}
