// declaredImageSize reads the size real encoders write; a header that declares a huge image is
// refused before decoding, naming the file (a damaged header would cost gigabytes otherwise).
#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/io/DepthImage.h"
#include "vdbpaint/io/internal/ImageHeader.h"

#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

std::vector<uchar> encoded(const std::string& ext, const cv::Mat& image)
{
    std::vector<uchar> bytes;
    EXPECT_TRUE(cv::imencode(ext, image, bytes)) << ext;
    return bytes;
}

std::vector<uchar> fileBytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& file, const std::vector<uchar>& bytes)
{
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

} // namespace

TEST(ImageHeader, ReadsTheSizeThatPngJpegAndExrEncodersWrite)
{
    const cv::Mat colour(37, 53, CV_8UC3, cv::Scalar(10, 20, 30));
    EXPECT_EQ(internal::declaredImageSize(encoded(".png", colour)), cv::Size(53, 37));
    EXPECT_EQ(internal::declaredImageSize(encoded(".jpg", colour)), cv::Size(53, 37));
    TempDir tmp;
    writeDepthExr(tmp.path / "d.exr", cv::Mat(19, 23, CV_32FC1, cv::Scalar(1.5f)));
    EXPECT_EQ(internal::declaredImageSize(fileBytes(tmp.path / "d.exr")), cv::Size(23, 19));
    EXPECT_FALSE(internal::declaredImageSize(encoded(".bmp", colour)));
    EXPECT_FALSE(internal::declaredImageSize({0xFF, 0xD8, 0xFF}));
}

TEST(ImageHeader, AHugeDeclaredSizeIsRefusedBeforeDecoding)
{
    TempDir tmp;
    std::vector<uchar> png = encoded(".png", cv::Mat(3, 4, CV_16UC1, cv::Scalar(1000)));
    png[17] = 0x01; // width 4 -> 65540 (IHDR width, big-endian, at bytes 16..19)
    writeBytes(tmp.path / "d.png", png);
    const std::string msg = messageOf<FrameError>([&] { readDepthImage(tmp.path / "d.png", 1000.0); });
    EXPECT_PRED2(contains, msg, (tmp.path / "d.png").string() + ": its header declares a 65540x3 image");
    EXPECT_PRED2(contains, msg, "damaged");
    // Within the side limit, but beyond a memory budget.
    png[17] = 0;
    png[18] = 0x30; // width 12292
    png[22] = 0x30; // height 12291
    writeBytes(tmp.path / "d.png", png);
    setMemoryBudget(uint64_t(1) << 30);
    const std::string budget = messageOf<FrameError>([&] { readLabelImage(tmp.path / "d.png"); });
    setMemoryBudget(0);
    EXPECT_PRED2(contains, budget, (tmp.path / "d.png").string() + ": a 12292x12291 image would need about");
}

// Found by FuzzDepthImage: through OpenCV's decoder (label images), an OpenEXR attribute that
// claims more bytes than the file has was allocated before being read.
TEST(ImageHeader, AnExrAttributeLargerThanTheFileIsRefusedOnEveryDecodingPath)
{
    TempDir tmp;
    writeDepthExr(tmp.path / "d.exr", cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.5f)));
    std::vector<uchar> exr = fileBytes(tmp.path / "d.exr");
    // After the magic number and version (8 bytes), "channels\0chlist\0" and its int32 size.
    ASSERT_EQ(std::string(exr.begin() + 8, exr.begin() + 16), "channels");
    const int32_t huge = 0x7fffffff;
    std::memcpy(&exr[24], &huge, 4);
    writeBytes(tmp.path / "labels.png", exr);
    const std::string msg = messageOf<FrameError>([&] { readLabelImage(tmp.path / "labels.png"); });
    EXPECT_PRED2(contains, msg, (tmp.path / "labels.png").string() + ": damaged OpenEXR header: attribute 'channels'");
}

// Found by FuzzDepthImage: OpenEXR reads a channel list until its empty name, whatever the
// attribute's size, so a list longer than its size shifted every later field (and the next
// "size" asked for gigabytes). The parts must end where the attribute does.
TEST(ImageHeader, AnExrChannelListLongerThanItsAttributeIsRefused)
{
    TempDir tmp;
    writeDepthExr(tmp.path / "d.exr", cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.5f)));
    std::vector<uchar> exr = fileBytes(tmp.path / "d.exr");
    int32_t size = 0;
    std::memcpy(&size, &exr[24], 4);
    size -= 2;
    std::memcpy(&exr[24], &size, 4);
    for (const char* name : {"d.exr", "labels.png"}) {
        writeBytes(tmp.path / name, exr);
        const std::string msg = messageOf<FrameError>([&] {
            if (std::string(name) == "d.exr") readDepthImage(tmp.path / name, 1000.0);
            else readLabelImage(tmp.path / name);
        });
        EXPECT_PRED2(contains, msg, (tmp.path / name).string() + ": damaged OpenEXR header: attribute 'channels': ");
    }
}

// Found by FuzzColorImage: bytes with "DICM" at offset 128 went to OpenCV's DICOM decoder, whose
// library asserts (the process aborts) on damaged input. Frames are PNG, JPEG, EXR, TIFF, BMP or
// PNM; anything else, or anything DICOM-like, is a frame error.
TEST(ImageHeader, OnlyFrameFormatsReachTheDecoders)
{
    TempDir tmp;
    std::vector<uchar> png = encoded(".png", cv::Mat(40, 40, CV_8UC3, cv::Scalar(1, 2, 3)));
    ASSERT_GT(png.size(), 132u);
    std::memcpy(&png[128], "DICM", 4);
    writeBytes(tmp.path / "dicom.png", png);
    writeBytes(tmp.path / "gif.png", {'G', 'I', 'F', '8', '9', 'a', 1, 0, 1, 0});
    for (const char* name : {"dicom.png", "gif.png"}) {
        const std::string msg = messageOf<FrameError>([&] { readColorImage(tmp.path / name); });
        EXPECT_PRED2(contains, msg, (tmp.path / name).string() + ": not a PNG, JPEG, OpenEXR, TIFF, BMP or PNM image");
    }
}
