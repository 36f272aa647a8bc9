#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"
#include "vdbpaint/io/SequenceReader.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <future>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

fs::path redKitchen() { return sharedData() / "7scenes-redkitchen"; }

/// Copies frame @a number of redkitchen into @a dir as frame 0 (depth PNG, colour, pose).
void copyRedKitchenFrame(const fs::path& dir, int number)
{
    const std::string from = fmt::format("frame-{:06d}", number);
    for (const char* part : {".depth.png", ".color.jpg", ".pose.txt"})
        fs::copy_file(redKitchen() / (from + part), dir / (std::string("frame-000000") + part));
}

} // namespace

TEST(SevenScenesReader, DetectsRedKitchenWithAllFramesInOrder)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const auto seq = openSequence(redKitchen());
    EXPECT_EQ(seq->format(), "7scenes");
    ASSERT_EQ(seq->size(), 1000u);
    EXPECT_EQ(fs::path(seq->frameName(0)).filename(), "frame-000000.depth.png");
    EXPECT_EQ(fs::path(seq->frameName(10)).filename(), "frame-000010.depth.png");
    EXPECT_EQ(fs::path(seq->frameName(999)).filename(), "frame-000999.depth.png");
}

TEST(SevenScenesReader, FrameZeroHasFileIntrinsicsAndMetricDepth)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const RgbdFrame f = openSequence(redKitchen())->read(0);
    EXPECT_EQ(f.intrinsics.fx, 585.0);
    EXPECT_EQ(f.intrinsics.fy, 585.0);
    EXPECT_EQ(f.intrinsics.cx, 320.0);
    EXPECT_EQ(f.intrinsics.cy, 240.0);
    EXPECT_EQ(f.intrinsics.width, 640);
    EXPECT_EQ(f.intrinsics.height, 480);
    ASSERT_EQ(f.depth.type(), CV_32FC1);
    const float median = medianValidDepth(f.depth);
    EXPECT_GT(median, 0.5f);
    EXPECT_LT(median, 3.0f);
    const cv::Mat raw = cv::imread((redKitchen() / "frame-000000.depth.png").string(), cv::IMREAD_ANYDEPTH);
    EXPECT_FLOAT_EQ(f.depth.at<float>(240, 320), raw.at<uint16_t>(240, 320) / 1000.0f);
}

TEST(SevenScenesReader, NoReadingValue65535IsInvalid)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    // Frame 865 holds thousands of 65535 ("no reading") pixels.
    const cv::Mat raw = cv::imread((redKitchen() / "frame-000865.depth.png").string(), cv::IMREAD_ANYDEPTH);
    const cv::Mat noReading = raw == 65535;
    ASSERT_GT(cv::countNonZero(noReading), 1000);
    const RgbdFrame f = openSequence(redKitchen())->read(865);
    double maxDepth = 0.0;
    cv::minMaxLoc(f.depth, nullptr, &maxDepth);
    EXPECT_LT(maxDepth, 5.0);
    EXPECT_EQ(cv::countNonZero((f.depth > 0) & noReading), 0);
}

TEST(SevenScenesReader, PoseIsTheFilesMatrix)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const auto seq = openSequence(redKitchen());
    for (size_t i : {size_t(0), size_t(500)}) {
        const Eigen::Matrix4d expected = readMatrix(redKitchen() / fmt::format("frame-{:06d}.pose.txt", i));
        EXPECT_LT((seq->read(i).cameraToWorld.matrix() - expected).cwiseAbs().maxCoeff(), 1e-12) << "frame " << i;
    }
}

TEST(SevenScenesReader, ColourIsRgbOfTheJpeg)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const RgbdFrame f = openSequence(redKitchen())->read(0);
    ASSERT_EQ(f.color.type(), CV_8UC3);
    const cv::Mat bgr = cv::imread((redKitchen() / "frame-000000.color.jpg").string(), cv::IMREAD_COLOR);
    cv::Mat expected;
    cv::cvtColor(bgr, expected, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(f.color, expected, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(f.color, bgr, cv::NORM_INF), 0.0); // the swap is visible in this image
}

TEST(SevenScenesReader, ConcurrentReadsEqualSerialReads)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    const auto seq = openSequence(redKitchen());
    std::vector<std::future<RgbdFrame>> futures;
    for (size_t i = 0; i < 8; ++i) futures.push_back(std::async(std::launch::async, [&, i] { return seq->read(i); }));
    for (size_t i = 0; i < 8; ++i) {
        const RgbdFrame parallel = futures[i].get();
        const RgbdFrame serial = seq->read(i);
        EXPECT_EQ(parallel.name, serial.name);
        EXPECT_EQ(cv::norm(parallel.depth, serial.depth, cv::NORM_INF), 0.0) << i;
        EXPECT_EQ(cv::norm(parallel.color, serial.color, cv::NORM_INF), 0.0) << i;
        EXPECT_TRUE(parallel.cameraToWorld.isApprox(serial.cameraToWorld)) << i;
    }
}

TEST(SevenScenesReader, ExrDepthLayoutReadsMetresAndDefaultsToKinect)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    const cv::Mat metres = readDepthImage(redKitchen() / "frame-000002.depth.png", 1000.0);
    writeDepthExr(tmp.path / "frame-000007.depth.exr", metres);
    cv::imwrite((tmp.path / "frame-000007.color.png").string(),
                cv::imread((redKitchen() / "frame-000002.color.jpg").string()));
    fs::copy_file(redKitchen() / "frame-000002.pose.txt", tmp.path / "frame-000007.pose.txt");

    SequenceOptions opts;
    opts.depthScale = 1.0; // must not touch EXR depth, which is already metres
    const auto seq = openSequence(tmp.path, opts);
    EXPECT_EQ(seq->format(), "7scenes");
    ASSERT_EQ(seq->size(), 1u);
    const RgbdFrame f = seq->read(0);
    EXPECT_EQ(cv::norm(f.depth, metres, cv::NORM_INF), 0.0);
    EXPECT_EQ(f.color.size(), metres.size());
    EXPECT_EQ(f.intrinsics.fx, 585.0); // no camera-intrinsics.txt: the "kinect" preset
    EXPECT_EQ(f.intrinsics.cx, 320.0);
}

TEST(SevenScenesReader, IntrinsicsAndScaleOptionsOverrideTheFolder)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    SequenceOptions opts;
    opts.intrinsics = parseIntrinsics("500,501,300,200");
    opts.depthScale = 500.0;
    const RgbdFrame f = openSequence(redKitchen(), opts)->read(0);
    EXPECT_EQ(f.intrinsics.fx, 500.0);
    EXPECT_EQ(f.intrinsics.cy, 200.0);
    EXPECT_EQ(f.intrinsics.width, 640);
    const cv::Mat raw = cv::imread((redKitchen() / "frame-000000.depth.png").string(), cv::IMREAD_ANYDEPTH);
    EXPECT_FLOAT_EQ(f.depth.at<float>(240, 320), raw.at<uint16_t>(240, 320) / 500.0f);
}

TEST(SevenScenesReader, NanPoseIsFrameErrorNamingThePoseFile)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 0);
    writeText(tmp.path / "frame-000000.pose.txt", "1 0 0 nan\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    const auto seq = openSequence(tmp.path);
    const std::string msg = messageOf<FrameError>([&] { seq->read(0); });
    EXPECT_PRED2(contains, msg, (tmp.path / "frame-000000.pose.txt").string());
    EXPECT_PRED2(contains, msg, "not finite");
}

TEST(SevenScenesReader, ColourOfWrongSizeIsFrameErrorNamingTheColourFile)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 0);
    cv::Mat small;
    cv::resize(cv::imread((tmp.path / "frame-000000.color.jpg").string()), small, cv::Size(320, 240));
    cv::imwrite((tmp.path / "frame-000000.color.jpg").string(), small);
    const std::string msg = messageOf<FrameError>([&] { openSequence(tmp.path)->read(0); });
    EXPECT_PRED2(contains, msg, (tmp.path / "frame-000000.color.jpg").string() + ": wrong size 320x240, depth is 640x480");
}

TEST(SevenScenesReader, TruncatedDepthIsFrameErrorOnlyForThatFrame)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 0);
    for (const char* part : {".color.jpg", ".pose.txt"})
        fs::copy_file(redKitchen() / (std::string("frame-000003") + part), tmp.path / (std::string("frame-000003") + part));
    copyPrefix(redKitchen() / "frame-000003.depth.png", tmp.path / "frame-000003.depth.png", 4096);
    const auto seq = openSequence(tmp.path);
    ASSERT_EQ(seq->size(), 2u);
    EXPECT_NO_THROW(seq->read(0));
    const std::string msg = messageOf<FrameError>([&] { seq->read(1); });
    EXPECT_EQ(msg.rfind((tmp.path / "frame-000003.depth.png").string() + ": ", 0), 0u) << msg;
}

TEST(SevenScenesReader, DamagedDepthIsReportedBeforeDamagedColour)
{
    // Depth and colour are decoded side by side; the error must not depend on which fails first.
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 0);
    fs::remove(tmp.path / "frame-000000.color.jpg");
    copyPrefix(redKitchen() / "frame-000000.color.jpg", tmp.path / "frame-000000.color.jpg", 100);
    const auto seq = openSequence(tmp.path);
    const std::string colourOnly = messageOf<FrameError>([&] { seq->read(0); });
    EXPECT_EQ(colourOnly.rfind((tmp.path / "frame-000000.color.jpg").string() + ": ", 0), 0u) << colourOnly;
    fs::remove(tmp.path / "frame-000000.depth.png");
    copyPrefix(redKitchen() / "frame-000000.depth.png", tmp.path / "frame-000000.depth.png", 4096);
    for (int run = 0; run < 20; ++run) {
        const std::string both = messageOf<FrameError>([&] { seq->read(0); });
        ASSERT_EQ(both.rfind((tmp.path / "frame-000000.depth.png").string() + ": ", 0), 0u) << both;
    }
}

TEST(SevenScenesReader, FolderWithoutPoseFilesIsASequenceWithoutPoses)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 5);
    fs::remove(tmp.path / "frame-000000.pose.txt");
    const auto seq = openSequence(tmp.path);
    EXPECT_FALSE(seq->hasPoses());
    const RgbdFrame f = seq->read(0);
    EXPECT_TRUE(f.cameraToWorld.isApprox(Pose::Identity()));
    EXPECT_EQ(f.depth.cols, 640);
    EXPECT_TRUE(openSequence(redKitchen())->hasPoses());
}

TEST(SevenScenesReader, OneMissingPoseFileAmongOthersIsAFrameErrorNamingIt)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    copyRedKitchenFrame(tmp.path, 5);
    for (const char* part : {".depth.png", ".color.jpg"})
        fs::copy_file(redKitchen() / (std::string("frame-000006") + part), tmp.path / (std::string("frame-000001") + part));
    const auto seq = openSequence(tmp.path);
    EXPECT_TRUE(seq->hasPoses());
    EXPECT_NO_THROW(seq->read(0));
    const std::string msg = messageOf<FrameError>([&] { seq->read(1); });
    EXPECT_PRED2(contains, msg, (tmp.path / "frame-000001.pose.txt").string());
}
