// vdbpaint-viewer --sequence on a sequence without poses (the built-in room rendered by `vdbpaint
// sample`, its poses removed): it tracks the camera as `fuse --track` does (same poses, same
// volume), shows the tracked frustum and the tracking state, skips lost and depthless frames,
// and stops the replay at the first of them with --strict.
#include "ViewerRunner.h"
#include "../track/TrackFixtures.h"

#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fmt/format.h>

#include <cstdio>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The viewer's replay of frames 0 to @a frames - 1 at @a voxel metres (it fuses the first as it
/// opens; each `key n` one more), and the same frames fused by the CLI.
std::string replay(int frames, double voxel)
{
    return fmt::format("--sequence seq --frames 0:{} --voxel {} --size 320x240 --events events.txt", frames, voxel);
}
std::string fuse(int frames, double voxel) { return fmt::format("fuse seq --frames 0:{} --voxel {}", frames, voxel); }
/// The frustum's colours (ViewerWindow.cpp) in a BGR screenshot: tracked, lost.
const cv::Vec3b kTrackedBgr(26, 217, 255), kLostBgr(26, 26, 255);

std::string repeat(const std::string& line, int times)
{
    std::string text;
    for (int i = 0; i < times; ++i) text += line + "\n";
    return text;
}

/// Events that turn following off, look at the whole room, take @a name.png, then turn following
/// back on (which hides the frustum) and take hidden-@a name.png from the same camera.
std::string frustumScreenshots(const std::string& name)
{
    return "key f\nkey r\nscreenshot " + name + ".png\nkey f\nscreenshot hidden-" + name + ".png\n";
}

/// Pixels of the screenshot @a name.png within 30 of @a bgr in each channel, less those of hidden-@a name.png.
int frustumPixels(const fs::path& dir, const std::string& name, const cv::Vec3b& bgr)
{
    const auto count = [&](const fs::path& file) {
        const cv::Mat image = cv::imread(file.string());
        EXPECT_FALSE(image.empty()) << file;
        cv::Mat near;
        cv::inRange(image, cv::Scalar(std::max(0, bgr[0] - 30), std::max(0, bgr[1] - 30), std::max(0, bgr[2] - 30)),
                    cv::Scalar(std::min(255, bgr[0] + 30), std::min(255, bgr[1] + 30), std::min(255, bgr[2] + 30)), near);
        return image.empty() ? 0 : cv::countNonZero(near);
    };
    const int shown = count(dir / (name + ".png")), hidden = count(dir / ("hidden-" + name + ".png"));
    std::printf("frustum-coloured pixels in %s.png: %d, without the frustum: %d\n", name.c_str(), shown, hidden);
    return shown - hidden;
}

/// The rendered poses of frames 0 to @a frames - 1 of @a seq, timed by frame index.
Trajectory renderedPoses(const fs::path& seq, int frames)
{
    Trajectory poses;
    for (int i = 0; i < frames; ++i) poses.push_back({double(i), readPoseFile(seq / fmt::format("frame-{:06d}.pose.txt", i))});
    return poses;
}

/// Same active sdf voxels, with the same values.
void expectSameSdf(const Scene& a, const Scene& b)
{
    ASSERT_EQ(a.sdf->activeVoxelCount(), b.sdf->activeVoxelCount());
    const openvdb::FloatGrid::ConstAccessor acc = a.sdf->getConstAccessor();
    size_t different = 0;
    for (auto it = b.sdf->cbeginValueOn(); it; ++it)
        different += !acc.isValueOn(it.getCoord()) || std::abs(acc.getValue(it.getCoord()) - *it) > 1e-5f;
    EXPECT_EQ(different, 0u) << "of " << b.sdf->activeVoxelCount() << " voxels";
}

} // namespace

TEST(ViewerTracking, AReplayWithoutPosesTracksAsFuseTrackDoesAndPaintsMeanwhile)
{
    TempDir dir;
    ASSERT_EQ(runCli(dir.path, kTrackingSample, "sample").rc, 0);
    const Trajectory rendered = renderedPoses(dir.path / "seq", 12);
    removePoses(dir.path / "seq");
    // A stroke half-way, on the sensor's view; frames fuse on around it.
    writeText(dir.path / "events.txt",
              repeat("key n", 5) + "class 1\npaint 150 120 170 120\n" + repeat("key n", 6) + frustumScreenshots("tracked"));
    const CliResult r = runViewer(dir.path, replay(12, 0.01) + " --save viewer.vdb --poses-out viewer.txt");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("seq: the sequence has no camera poses: tracking the camera"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame 12/12"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("tracking (no poses): tracked | "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" mm | 0 lost, 0 without depth"), std::string::npos) << r.out;
    EXPECT_GT(frustumPixels(dir.path, "tracked", kTrackedBgr), 30) << "the tracked frustum";

    const CliResult cli = runCli(dir.path, fuse(12, 0.01) + " -o cli.vdb --poses-out cli.txt", "fuse");
    ASSERT_EQ(cli.rc, 0) << cli.all();
    EXPECT_EQ(readText(dir.path / "viewer.txt"), readText(dir.path / "cli.txt")) << "the same poses as fuse --track";
    const Scene painted = Scene::load(dir.path / "viewer.vdb");
    expectSameSdf(painted, Scene::load(dir.path / "cli.vdb"));
    const Trajectory tracked = readTumTrajectory(dir.path / "viewer.txt");
    ASSERT_EQ(tracked.size(), 12u);
    const PoseDifference d = largestDifference(tracked, rendered);
    EXPECT_LT(d.metres, 0.01);
    EXPECT_LT(d.degrees, 1.0);
    ASSERT_TRUE(painted.userLabel) << r.out;
    EXPECT_GT(painted.userLabel->activeVoxelCount(), 0u);
}

TEST(ViewerTracking, LostAndDepthlessFramesAreReportedAndNotIntegratedAndStrictStopsThere)
{
    TempDir dir;
    ASSERT_EQ(runCli(dir.path, kTrackingSample, "sample").rc, 0);
    const fs::path seq = dir.path / "seq";
    removePoses(seq);
    // The sequence starts with an empty frame; frame 5 sees a wall that is not in the model.
    writeDepth(seq / "frame-000000.depth.png", cv::Mat::zeros(120, 160, CV_16UC1));
    writeDepth(seq / "frame-000005.depth.png", cv::Mat(120, 160, CV_16UC1, cv::Scalar(600)));
    // Frames 1-5 (a lost frame leaves the camera at the last good pose), the frustum, the rest.
    writeText(dir.path / "events.txt", repeat("key n", 5) + frustumScreenshots("lost") + repeat("key n", 6));
    const CliResult r = runViewer(dir.path, replay(12, 0.02) + " --save viewer.vdb --poses-out viewer.txt");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("skipped seq/frame-000000.depth.png: no valid depth"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("skipped seq/frame-000005.depth.png: tracking lost"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("tracking (no poses): LOST | "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\nlost: "), std::string::npos) << "the reason: " << r.out;
    EXPECT_NE(r.out.find("| 1 lost, 1 without depth"), std::string::npos) << r.out;
    EXPECT_GT(frustumPixels(dir.path, "lost", kLostBgr), 30) << "the frustum turns red";

    // The lost frame was not integrated: the volume and poses are those of fuse, which skips it.
    const CliResult cli = runCli(dir.path, fuse(12, 0.02) + " -o cli.vdb --poses-out cli.txt", "fuse");
    ASSERT_EQ(cli.rc, 0) << cli.all();
    const Trajectory tracked = readTumTrajectory(dir.path / "viewer.txt");
    ASSERT_EQ(tracked.size(), 10u);
    EXPECT_EQ(tracked.front().time, 1.0);
    EXPECT_EQ(tracked[4].time, 6.0);
    EXPECT_EQ(readText(dir.path / "viewer.txt"), readText(dir.path / "cli.txt"));
    expectSameSdf(Scene::load(dir.path / "viewer.vdb"), Scene::load(dir.path / "cli.vdb"));

    // --strict: the replay stops at the lost frame (later keys fuse nothing); exit status 1.
    fs::copy_file(seq / "frame-000001.depth.png", seq / "frame-000000.depth.png", fs::copy_options::overwrite_existing);
    writeText(dir.path / "events.txt", repeat("key n", 7));
    const CliResult strict = runViewer(dir.path, replay(8, 0.02) + " --strict --save strict.vdb --poses-out strict.txt");
    EXPECT_EQ(strict.rc, 1) << strict.out;
    EXPECT_NE(strict.out.find("the replay stopped at seq/frame-000005.depth.png: tracking lost"), std::string::npos) << strict.out;
    EXPECT_NE(strict.out.find("error: seq/frame-000005.depth.png: tracking lost"), std::string::npos) << strict.out;
    EXPECT_EQ(readTumTrajectory(dir.path / "strict.txt").size(), 5u) << "frames 0-4";
}
