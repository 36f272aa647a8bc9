#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

fs::path iclLivingRoom() { return sharedData() / "icl-livingroom1"; }
fs::path openFormats() { return sharedData() / "formats"; }

void expectPrimesense(const Intrinsics& k)
{
    EXPECT_EQ(k.fx, 525.0);
    EXPECT_EQ(k.fy, 525.0);
    EXPECT_EQ(k.cx, 319.5);
    EXPECT_EQ(k.cy, 239.5);
    EXPECT_EQ(k.width, 640);
    EXPECT_EQ(k.height, 480);
}

/// A redwood folder in @a dir with the first @a frames depth/colour images of formats/ and the
/// trajectory text @a log.
void makeRedwoodFolder(const fs::path& dir, int frames, const std::string& log)
{
    fs::create_directories(dir / "depth");
    fs::create_directories(dir / "color");
    for (int i = 0; i < frames; ++i) {
        const std::string n = fmt::format("{:05d}", i);
        fs::copy_file(openFormats() / "depth" / (n + ".png"), dir / "depth" / (n + ".png"));
        fs::copy_file(openFormats() / "color" / (n + ".jpg"), dir / "color" / (n + ".jpg"));
    }
    writeText(dir / "trajectory.log", log);
}

std::string identityEntry(int id) { return fmt::format("{0} {0} {1}\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", id, id + 1); }

} // namespace

TEST(RedwoodReader, IclLivingRoomIsDetectedWithPrimesenseIntrinsics)
{
    VDBPAINT_REQUIRE_DATA("icl-livingroom1");
    const auto seq = openSequence(iclLivingRoom());
    EXPECT_EQ(seq->format(), "redwood");
    ASSERT_EQ(seq->size(), 211u);
    const RgbdFrame f = seq->read(0);
    expectPrimesense(f.intrinsics);
    EXPECT_EQ(fs::path(f.name).filename(), "00000.png");
    EXPECT_EQ(f.color.size(), f.depth.size());
    const float median = medianValidDepth(f.depth);
    EXPECT_GT(median, 0.5f);
    EXPECT_LT(median, 5.0f);
}

TEST(RedwoodReader, PoseOfFrameOneIsTheTrajectoryEntry)
{
    VDBPAINT_REQUIRE_DATA("icl-livingroom1");
    const auto seq = openSequence(iclLivingRoom());
    const Eigen::Matrix4d expected = readMatrix(iclLivingRoom() / "trajectory.log", 6); // entry 1: lines 7-10
    EXPECT_LT((seq->read(1).cameraToWorld.matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT((seq->read(0).cameraToWorld.matrix() - expected).cwiseAbs().maxCoeff(), 1e-4); // entries differ
}

TEST(RedwoodReader, Open3dFormatsFolderUsesColorFolderAndMillimetres)
{
    VDBPAINT_REQUIRE_DATA("formats");
    const auto seq = openSequence(openFormats());
    EXPECT_EQ(seq->format(), "redwood");
    ASSERT_EQ(seq->size(), 5u);
    const RgbdFrame f = seq->read(1);
    expectPrimesense(f.intrinsics);
    const Eigen::Matrix4d expected = readMatrix(openFormats() / "trajectory.log", 6);
    EXPECT_LT((f.cameraToWorld.matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);

    cv::Mat rgb = cv::imread((openFormats() / "color" / "00001.jpg").string());
    cv::cvtColor(rgb, rgb, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(f.color, rgb, cv::NORM_INF), 0.0);
    const cv::Mat raw = cv::imread((openFormats() / "depth" / "00001.png").string(), cv::IMREAD_ANYDEPTH);
    EXPECT_FLOAT_EQ(f.depth.at<float>(100, 200), raw.at<uint16_t>(100, 200) / 1000.0f);
}

TEST(RedwoodReader, FrameCountIsTheShorterOfDepthAndTrajectory)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeRedwoodFolder(tmp.path, 3, identityEntry(0) + identityEntry(1));
    EXPECT_EQ(openSequence(tmp.path)->size(), 2u);
    writeText(tmp.path / "trajectory.log", identityEntry(0) + identityEntry(1) + identityEntry(2) + identityEntry(3));
    EXPECT_EQ(openSequence(tmp.path)->size(), 3u);
}

TEST(RedwoodReader, BadTrajectoryEntryIsFrameErrorNamingTheEntry)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeRedwoodFolder(tmp.path, 2, identityEntry(0) + "1 1 2\nnan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    const auto seq = openSequence(tmp.path);
    EXPECT_NO_THROW(seq->read(0));
    const std::string msg = messageOf<FrameError>([&] { seq->read(1); });
    EXPECT_PRED2(contains, msg, (tmp.path / "trajectory.log").string() + " entry 1");
}

TEST(RedwoodReader, MalformedTrajectoryIsInputErrorNamingTheLine)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeRedwoodFolder(tmp.path, 2, identityEntry(0) + "1 1 2\n1 0 0\n");
    const std::string msg = messageOf<InputError>([&] { openSequence(tmp.path); });
    EXPECT_PRED2(contains, msg, (tmp.path / "trajectory.log").string() + ":7:");
}

TEST(RedwoodReader, IntrinsicsOptionOverridesPrimesense)
{
    VDBPAINT_REQUIRE_DATA("formats");
    SequenceOptions opts;
    opts.intrinsics = parseIntrinsics("481.2,480,319.5,239.5"); // ICL-NUIM's own calibration
    const RgbdFrame f = openSequence(openFormats(), opts)->read(0);
    EXPECT_EQ(f.intrinsics.fx, 481.2);
    EXPECT_EQ(f.intrinsics.fy, 480.0);
    EXPECT_EQ(f.intrinsics.width, 640);
    EXPECT_EQ(f.intrinsics.height, 480);
}

TEST(RedwoodReader, FolderWithoutTrajectoryIsASequenceWithoutPoses)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeRedwoodFolder(tmp.path, 3, "");
    fs::remove(tmp.path / "trajectory.log");
    const auto seq = openSequence(tmp.path);
    EXPECT_EQ(seq->format(), "redwood");
    EXPECT_FALSE(seq->hasPoses());
    ASSERT_EQ(seq->size(), 3u);
    const RgbdFrame f = seq->read(2);
    EXPECT_TRUE(f.cameraToWorld.isApprox(Pose::Identity()));
    EXPECT_FALSE(f.color.empty());
    EXPECT_FALSE(seq->timestamp(2).has_value());
}

TEST(RedwoodReader, DepthFolderAloneIsNotDetected)
{
    TempDir tmp;
    fs::create_directories(tmp.path / "depth");
    EXPECT_THROW(openSequence(tmp.path), InputError);
}
