#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

fs::path otherFormats() { return sharedData() / "formats" / "other_formats"; }

/// A TUM folder in @a dir: three depth frames at t = 1, 2, 3 s; colour at t + 0.01 s for the
/// first two only (so frame 3 must be dropped); poses at t + 0.01 s from @a groundtruth.
void makeTumFolder(const fs::path& dir, const std::string& groundtruth)
{
    fs::create_directories(dir / "rgb");
    fs::create_directories(dir / "depth");
    for (const char* t : {"1.000000", "2.000000", "3.000000"})
        fs::copy_file(otherFormats() / "TUM_depth.png", dir / "depth" / (std::string(t) + ".png"));
    for (const char* t : {"1.010000", "2.010000"})
        fs::copy_file(otherFormats() / "TUM_color.png", dir / "rgb" / (std::string(t) + ".png"));
    writeText(dir / "depth.txt", "# depth maps\n# file: 'test'\n# timestamp filename\n"
                                 "1.000000 depth/1.000000.png\n2.000000 depth/2.000000.png\n3.000000 depth/3.000000.png\n");
    writeText(dir / "rgb.txt", "# color images\n# timestamp filename\n"
                               "2.010000 rgb/2.010000.png\n1.010000 rgb/1.010000.png\n");
    writeText(dir / "groundtruth.txt", "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n" + groundtruth);
}

// A 90 degree rotation about z: qz = qw = sqrt(1/2).
const std::string kGroundtruth = "1.010000 0.5 -1.0 2.0 0 0 0.7071068 0.7071068\n"
                                 "2.010000 0 0 0 0 0 0 1\n"
                                 "3.010000 0 0 0 0 0 0 1\n";

} // namespace

TEST(TumReader, AssociatesByTimestampAndDropsFramesWithoutColour)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, kGroundtruth);
    const auto seq = openSequence(tmp.path);
    EXPECT_EQ(seq->format(), "tum");
    ASSERT_EQ(seq->size(), 2u);
    EXPECT_EQ(seq->frameName(0), (tmp.path / "depth/1.000000.png").string());
    EXPECT_EQ(seq->frameName(1), (tmp.path / "depth/2.000000.png").string());
    const RgbdFrame f = seq->read(0);
    cv::Mat rgb = cv::imread((otherFormats() / "TUM_color.png").string());
    cv::cvtColor(rgb, rgb, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(f.color, rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(f.intrinsics.fx, 525.0);
    EXPECT_EQ(f.intrinsics.cx, 319.5);
    EXPECT_EQ(f.intrinsics.width, 640);
}

TEST(TumReader, DepthScaleIs5000)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, kGroundtruth);
    const RgbdFrame f = openSequence(tmp.path)->read(1);
    const cv::Mat raw = cv::imread((otherFormats() / "TUM_depth.png").string(), cv::IMREAD_ANYDEPTH);
    ASSERT_EQ(raw.type(), CV_16UC1);
    int checked = 0;
    for (int y = 0; y < raw.rows; y += 37)
        for (int x = 0; x < raw.cols; x += 41) {
            EXPECT_FLOAT_EQ(f.depth.at<float>(y, x), raw.at<uint16_t>(y, x) / 5000.0f);
            checked += raw.at<uint16_t>(y, x) > 0;
        }
    EXPECT_GT(checked, 10);
    const float median = medianValidDepth(f.depth);
    EXPECT_GT(median, 0.3f);
    EXPECT_LT(median, 6.0f);
}

TEST(TumReader, QuaternionPoseIsCameraToWorld)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, kGroundtruth);
    const auto seq = openSequence(tmp.path);
    const Pose p = seq->read(0).cameraToWorld;
    EXPECT_TRUE(p.translation().isApprox(Eigen::Vector3d(0.5, -1.0, 2.0)));
    // Rotating +x by 90 degrees about z gives +y; the camera origin lands on the translation.
    EXPECT_LT((p.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-6);
    EXPECT_LT((p * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0.5, 0.0, 2.0)).norm(), 1e-6);
    EXPECT_TRUE(seq->read(1).cameraToWorld.isApprox(Pose::Identity()));
}

TEST(TumReader, FramesWithoutPoseAreDropped)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, "2.050000 0 0 0 0 0 0 1\n"); // 0.05 s off frame 2: too far
    EXPECT_THROW(openSequence(tmp.path), InputError);   // no frame has both: zero frames
    writeText(tmp.path / "groundtruth.txt", "1.015 0 0 0 0 0 0 1\n2.05 0 0 0 0 0 0 1\n");
    const auto seq = openSequence(tmp.path);
    ASSERT_EQ(seq->size(), 1u);
    EXPECT_EQ(seq->frameName(0), (tmp.path / "depth/1.000000.png").string());
}

TEST(TumReader, NonRotationQuaternionIsFrameErrorNamingTheLine)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, "1.01 0 0 0 0 0 0 1\n2.01 0 0 0 0 0 0.5 0.5\n");
    const auto seq = openSequence(tmp.path);
    EXPECT_NO_THROW(seq->read(0));
    const std::string msg = messageOf<FrameError>([&] { seq->read(1); });
    EXPECT_PRED2(contains, msg, (tmp.path / "groundtruth.txt").string() + ":4:"); // after 2 comment lines
}

TEST(TumReader, MissingGroundtruthGivesASequenceWithoutPosesAndTimestamps)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, kGroundtruth);
    fs::remove(tmp.path / "groundtruth.txt");
    const auto seq = openSequence(tmp.path);
    EXPECT_FALSE(seq->hasPoses());
    ASSERT_EQ(seq->size(), 2u); // the third depth frame has no colour image
    EXPECT_TRUE(seq->read(1).cameraToWorld.isApprox(Pose::Identity()));
    ASSERT_TRUE(seq->timestamp(1).has_value());
    EXPECT_DOUBLE_EQ(*seq->timestamp(1), 2.0);
}

TEST(TumReader, SequenceWithGroundtruthHasPoses)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    makeTumFolder(tmp.path, kGroundtruth);
    EXPECT_TRUE(openSequence(tmp.path)->hasPoses());
}
