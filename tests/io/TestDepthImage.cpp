#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"

#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Writes @a values as a half-float EXR whose only channel is @a channel, as renderers often do.
void writeHalfExrChannel(const fs::path& file, const std::string& channel, const cv::Mat& values)
{
    std::vector<Imath::half> halves(values.begin<float>(), values.end<float>());
    Imf::Header header(values.cols, values.rows);
    header.channels().insert(channel, Imf::Channel(Imf::HALF));
    Imf::OutputFile out(file.string().c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert(channel, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data()), sizeof(Imath::half),
                                  sizeof(Imath::half) * values.cols));
    out.setFrameBuffer(fb);
    out.writePixels(values.rows);
}

} // namespace

TEST(DepthImage, ExrRoundTripIsExact)
{
    TempDir tmp;
    cv::Mat depth(37, 53, CV_32FC1);
    cv::RNG rng(7);
    rng.fill(depth, cv::RNG::UNIFORM, 0.3, 9.0);
    const fs::path file = tmp.path / "d.exr";
    writeDepthExr(file, depth);
    const cv::Mat back = readDepthImage(file, 1000.0); // the PNG scale must not apply to EXR
    ASSERT_EQ(back.type(), CV_32FC1);
    ASSERT_EQ(back.size(), depth.size());
    EXPECT_EQ(cv::norm(back, depth, cv::NORM_INF), 0.0);
}

TEST(DepthImage, ExrInvalidValuesBecomeZero)
{
    TempDir tmp;
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    cv::Mat depth = (cv::Mat_<float>(1, 6) << nan, -1.0f, inf, 0.0f, 1.25f, -inf);
    writeDepthExr(tmp.path / "d.exr", depth);
    const cv::Mat back = readDepthImage(tmp.path / "d.exr", 1000.0);
    const std::vector<float> expected = {0, 0, 0, 0, 1.25f, 0};
    for (int i = 0; i < 6; ++i) EXPECT_EQ(back.at<float>(0, i), expected[i]) << "pixel " << i;
}

TEST(DepthImage, ExrDepthChannelIsFoundByRendererNames)
{
    TempDir tmp;
    const cv::Mat depth = (cv::Mat_<float>(2, 2) << 1.0f, 2.0f, 3.0f, 4.5f);
    for (const std::string channel : {"ViewLayer.Depth", "RenderLayer.Z", "depth", "R", "Y"}) {
        const fs::path file = tmp.path / (channel + ".exr");
        writeHalfExrChannel(file, channel, depth); // read back as float all the same
        const cv::Mat back = readDepthImage(file, 1000.0);
        EXPECT_EQ(cv::norm(back, depth, cv::NORM_INF), 0.0) << channel;
    }
}

TEST(DepthImage, ExrWithoutDepthChannelIsFrameErrorListingChannels)
{
    TempDir tmp;
    const fs::path file = tmp.path / "alpha.exr";
    writeHalfExrChannel(file, "A", cv::Mat(2, 2, CV_32FC1, cv::Scalar(1)));
    const std::string msg = messageOf<FrameError>([&] { readDepthImage(file, 1000.0); });
    EXPECT_EQ(msg.rfind(file.string() + ":", 0), 0u) << msg;
    EXPECT_PRED2(contains, msg, "no depth channel");
    EXPECT_PRED2(contains, msg, "A");
}

TEST(DepthImage, PngDepthIsScaledAndZeroStaysInvalid)
{
    TempDir tmp;
    const cv::Mat raw = (cv::Mat_<uint16_t>(1, 4) << 0, 1000, 65000, 65535);
    cv::imwrite((tmp.path / "d.png").string(), raw);
    const cv::Mat depth = readDepthImage(tmp.path / "d.png", 5000.0);
    EXPECT_EQ(depth.at<float>(0, 0), 0.0f);
    EXPECT_FLOAT_EQ(depth.at<float>(0, 1), 0.2f);
    EXPECT_FLOAT_EQ(depth.at<float>(0, 2), 13.0f);
    EXPECT_EQ(depth.at<float>(0, 3), 0.0f); // 65535 = no reading
}

TEST(DepthImage, DamagedFilesAreFrameErrorsNamingTheFile)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    TempDir tmp;
    const fs::path truncatedPng = tmp.path / "frame-000003.depth.png";
    copyPrefix(sharedData() / "7scenes-redkitchen" / "frame-000003.depth.png", truncatedPng, 2000);
    const fs::path garbagePng = tmp.path / "garbage.png";
    writeText(garbagePng, "this is not a PNG file at all");
    const fs::path truncatedExr = tmp.path / "truncated.exr";
    writeDepthExr(tmp.path / "whole.exr", cv::Mat(480, 640, CV_32FC1, cv::Scalar(1.5)));
    copyPrefix(tmp.path / "whole.exr", truncatedExr, 300);
    const fs::path garbageExr = tmp.path / "garbage.exr";
    writeText(garbageExr, "not an exr");
    for (const fs::path& file : {truncatedPng, garbagePng, truncatedExr, garbageExr, tmp.path / "missing.png"}) {
        const std::string msg = messageOf<FrameError>([&] { readDepthImage(file, 1000.0); });
        EXPECT_EQ(msg.rfind(file.string() + ": ", 0), 0u) << msg;
    }
}

// Found by fuzz/FuzzDepthImage: a header attribute claiming 2 GB made OpenEXR allocate and clear
// it before finding the file too short (10 s and 2 GB for 313 bytes).
TEST(DepthImage, ExrAttributeLargerThanTheFileIsRefusedBeforeOpenExrAllocatesIt)
{
    TempDir tmp;
    const fs::path file = tmp.path / "huge-attribute.exr";
    std::string bytes("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
    bytes += std::string("comments\0string\0", 16) + std::string("\xff\xff\xff\x7f", 4) + "a few bytes";
    std::ofstream(file, std::ios::binary) << bytes;
    const std::string msg = messageOf<FrameError>([&] { readDepthImage(file, 1000.0); });
    EXPECT_EQ(msg.rfind(file.string() + ": damaged OpenEXR header: attribute 'comments' claims 2147483647 bytes", 0), 0u)
        << msg;
}

// A data window beyond 16384 pixels a side is refused when OpenEXR opens the file: neither
// allocated nor measured (its width would overflow an int here).
TEST(DepthImage, ExrDataWindowBeyondTheSizeLimitIsFrameError)
{
    TempDir tmp;
    const fs::path file = tmp.path / "wide.exr";
    writeDepthExr(file, cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.0)));
    std::ifstream in(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key("dataWindow\0box2i\0", 17);
    const size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    const int32_t xMax = std::numeric_limits<int32_t>::max(); // the box, xMin yMin xMax yMax, follows its size
    std::memcpy(&bytes[at + key.size() + 4 + 8], &xMax, 4);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
    const std::string msg = messageOf<FrameError>([&] { readDepthImage(file, 1000.0); });
    EXPECT_EQ(msg.rfind(file.string() + ": ", 0), 0u) << msg;
}

TEST(DepthImage, ColourImageAsDepthIsFrameErrorSayingWhatItIs)
{
    VDBPAINT_REQUIRE_DATA("formats");
    const fs::path file = sharedData() / "formats" / "other_formats" / "TUM_color.png";
    const std::string msg = messageOf<FrameError>([&] { readDepthImage(file, 5000.0); });
    EXPECT_PRED2(contains, msg, file.string() + ": expected a 16-bit single-channel PNG, got 8-bit 3-channel");
}

TEST(DepthImage, ColourIsRgbOrder)
{
    TempDir tmp;
    cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(10, 20, 30)); // B=10, G=20, R=30
    cv::imwrite((tmp.path / "c.png").string(), bgr);
    const cv::Mat rgb = readColorImage(tmp.path / "c.png");
    ASSERT_EQ(rgb.type(), CV_8UC3);
    EXPECT_EQ(rgb.at<cv::Vec3b>(1, 1), cv::Vec3b(30, 20, 10));
}
