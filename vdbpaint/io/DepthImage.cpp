#include "vdbpaint/io/DepthImage.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/io/internal/ImageHeader.h"
#include "vdbpaint/io/internal/Readers.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfTestFile.h>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace vdbpaint {

namespace internal {

namespace {

constexpr int kMaxImageSide = 16384; ///< pixels; sensors and renders give a few thousand

bool endsWith(const std::string& s, std::string_view suffix)
{
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// "8-bit 3-channel" etc., for messages about an image of the wrong kind.
std::string describeMatType(const cv::Mat& m)
{
    static const char* const kDepthNames[] = {"8-bit", "8-bit signed", "16-bit", "16-bit signed",
                                              "32-bit integer", "32-bit float", "64-bit float", "16-bit float"};
    return fmt::format("{} {}-channel", kDepthNames[m.depth()], m.channels());
}

/// How a channel name ranks as depth, in the order renderers name it: 1 "Z", 2 a layer's "*.Z",
/// 3 "depth"/"*Depth"/"*.depth" (Blender, Arnold), and only then 4 "R" or 5 "Y" (depth saved as an
/// image). 0 = not depth.
int depthChannelRank(const std::string& name)
{
    if (name == "Z") return 1;
    if (endsWith(name, ".Z")) return 2;
    if (name == "depth" || endsWith(name, "Depth") || endsWith(name, ".depth")) return 3;
    if (name == "R") return 4;
    if (name == "Y") return 5;
    return 0;
}

/// The best-ranked depth channel (ties: the first by name, ChannelList's order); "" when none.
std::string findDepthChannel(const Imf::ChannelList& channels)
{
    std::string best;
    int bestRank = 0;
    for (auto it = channels.begin(); it != channels.end(); ++it) {
        const int rank = depthChannelRank(it.name());
        if (rank > 0 && (bestRank == 0 || rank < bestRank)) {
            best = it.name();
            bestRank = rank;
        }
    }
    return best;
}

std::string channelNames(const Imf::ChannelList& channels)
{
    std::string out;
    for (auto it = channels.begin(); it != channels.end(); ++it) out += (out.empty() ? "" : ", ") + std::string(it.name());
    return out.empty() ? "none" : out;
}

/// The size an attribute of @a type must have for OpenEXR to read exactly its bytes: it reads
/// fixed-size types whole whatever the stated size, so a mismatch would shift every later field.
/// 0 for types read by their size (string, opaque) or checked by exrValueProblem.
int exrFixedSize(const std::string& type)
{
    static const std::pair<const char*, int> kSizes[] = {
        {"box2i", 16}, {"box2f", 16}, {"compression", 1}, {"lineOrder", 1}, {"envmap", 1}, {"deepImageState", 1},
        {"float", 4},  {"int", 4},    {"double", 8},      {"v2i", 8},       {"v2f", 8},    {"v2d", 16},
        {"v3i", 12},   {"v3f", 12},   {"v3d", 24},        {"m33f", 36},     {"m33d", 72},  {"m44f", 64},
        {"m44d", 128}, {"chromaticities", 32}, {"keycode", 28}, {"timecode", 8}, {"rational", 8}, {"tiledesc", 9}};
    for (const auto& [name, size] : kSizes)
        if (type == name) return size;
    return 0;
}

uint32_t exrLittleEndian(const std::string& v, size_t at)
{
    uint32_t x = 0;
    for (int i = 3; i >= 0; --i) x = (x << 8) | uint8_t(v[at + size_t(i)]);
    return x;
}

/// What is wrong with the value @a v of an attribute of @a type whose parts OpenEXR sizes from
/// inside it (channel lists, previews, string vectors), or "" when they fit exactly.
std::string exrValueProblem(const std::string& type, const std::string& v)
{
    if (type == "chlist") { // per channel: name\0, 16 bytes; then \0
        size_t at = 0;
        while (at < v.size() && v[at] != '\0') {
            const size_t end = v.find('\0', at);
            if (end == std::string::npos || end - at > 255 || end + 17 > v.size()) return "a channel runs past the list";
            at = end + 17;
        }
        return at + 1 == v.size() ? "" : "the channel list does not end where its size says";
    }
    if (type == "preview") { // width, height, then 4 bytes a pixel
        if (v.size() < 8) return "a preview without its size";
        const uint64_t bytes = 8 + 4 * uint64_t(exrLittleEndian(v, 0)) * exrLittleEndian(v, 4);
        return bytes == v.size() ? "" : "the preview's pixels do not fill its size";
    }
    if (type == "stringvector") { // per string: int32 length, bytes
        for (size_t at = 0; at < v.size();) {
            if (at + 4 > v.size() || exrLittleEndian(v, at) > v.size() - at - 4) return "a string runs past the vector";
            at += 4 + exrLittleEndian(v, at);
        }
    }
    const int fixed = exrFixedSize(type);
    return fixed == 0 || size_t(fixed) == v.size() ? "" : fmt::format("a {} must have {} bytes", type, fixed);
}

/// OpenEXR allocates each header attribute at the size the file states before reading it, and
/// some parts at sizes stated inside the value, so a few hundred damaged bytes could ask for
/// gigabytes (found by fuzz/FuzzDepthImage): every attribute must fit in what is left of the file
/// and its parts in the attribute.
void checkExrAttributeSizes(const fs::path& file)
{
    const std::string path = file.string();
    std::error_code ec;
    const uintmax_t fileSize = fs::file_size(file, ec);
    std::ifstream in(file, std::ios::binary);
    char start[8]; // magic number, version and flags
    if (ec || !in.read(start, sizeof start)) throw FrameError(fmt::format("{}: cannot read the OpenEXR header", path));
    const bool multipart = (uint8_t(start[5]) & 0x10) != 0; // flag 0x1000: headers follow each other
    bool headerEmpty = true;
    for (std::string name, type; std::getline(in, name, '\0');) {
        if (name.empty()) { // the end of a header; of the last one when it is empty
            if (!multipart || headerEmpty) return;
            headerEmpty = true;
            continue;
        }
        headerEmpty = false;
        char sizeBytes[4];
        if (!std::getline(in, type, '\0') || !in.read(sizeBytes, sizeof sizeBytes)) break;
        int32_t size = 0;
        std::memcpy(&size, sizeBytes, sizeof size); // little-endian, as the file
        const uintmax_t left = fileSize - uintmax_t(in.tellg());
        if (size < 0 || uintmax_t(size) > left)
            throw FrameError(fmt::format("{}: damaged OpenEXR header: attribute '{}' claims {} bytes, the file has {} left",
                                         path, name.substr(0, 40), size, left));
        std::string value(size_t(size), '\0');
        in.read(value.data(), size);
        const std::string problem = exrValueProblem(type, value);
        if (!problem.empty())
            throw FrameError(fmt::format("{}: damaged OpenEXR header: attribute '{}': {}", path, name.substr(0, 40), problem));
    }
    throw FrameError(fmt::format("{}: damaged OpenEXR header: the file ends inside it", path));
}

/// What OpenEXR must not be given, by our reader or OpenCV's: attributes larger than the file,
/// data windows larger than kMaxImageSide a side (OpenEXR checks that on open).
void checkExrHeader(const fs::path& file)
{
    checkExrAttributeSizes(file);
    static const bool limited = (Imf::Header::setMaxImageSize(kMaxImageSide, kMaxImageSide), true);
    (void)limited;
}

cv::Mat readExrDepth(const fs::path& file)
{
    const std::string path = file.string();
    if (!Imf::isOpenExrFile(path.c_str())) throw FrameError(fmt::format("{}: not an OpenEXR file", path));
    checkExrHeader(file);
    cv::Mat depth;
    try {
        Imf::InputFile in(path.c_str());
        const Imf::ChannelList& channels = in.header().channels();
        const std::string channel = findDepthChannel(channels);
        if (channel.empty())
            throw FrameError(fmt::format("{}: no depth channel (Z, *.Z, *Depth, R or Y) among: {}", path,
                                         channelNames(channels)));
        const Imath::Box2i window = in.header().dataWindow();
        const int width = window.max.x - window.min.x + 1;
        const int height = window.max.y - window.min.y + 1;
        if (width <= 0 || height <= 0) throw FrameError(fmt::format("{}: empty data window", path));
        depth.create(height, width, CV_32FC1);
        Imf::FrameBuffer frameBuffer;
        // OpenEXR converts HALF/UINT channels to FLOAT on read.
        frameBuffer.insert(channel, Imf::Slice::Make(Imf::FLOAT, depth.data, window, sizeof(float), depth.step[0]));
        in.setFrameBuffer(frameBuffer);
        in.readPixels(window.min.y, window.max.y);
    } catch (const FrameError&) {
        throw;
    } catch (const std::exception& e) {
        throw FrameError(fmt::format("{}: cannot read OpenEXR depth: {}", path, e.what()));
    }
    // Renderers write background as +inf, 0 or a huge value; anything not a positive finite
    // distance is "no measurement".
    depth.forEach<float>([](float& z, const int*) {
        if (!std::isfinite(z) || z <= 0.0f) z = 0.0f;
    });
    return depth;
}

/// The bytes of @a file. @throw FrameError naming it when it cannot be read.
std::vector<uchar> readBytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad() || (!in.eof() && in.fail())) throw FrameError(fmt::format("{}: cannot read the file", file.string()));
    return bytes;
}

/// A JPEG stream starts with FF D8 FF and ends with the end-of-image marker FF D9 (perhaps
/// followed by padding). libjpeg decodes a truncated one without an error: it prints "Premature
/// end of JPEG file", without the file name, and fills the rest of the image with grey.
void checkJpegIsComplete(const std::vector<uchar>& bytes, const fs::path& file)
{
    if (bytes.size() < 3 || bytes[0] != 0xFF || bytes[1] != 0xD8 || bytes[2] != 0xFF) return;
    const size_t tail = bytes.size() - std::min<size_t>(bytes.size(), 64);
    for (size_t i = bytes.size() - 1; i > tail; --i)
        if (bytes[i - 1] == 0xFF && bytes[i] == 0xD9) return;
    throw FrameError(fmt::format("{}: truncated JPEG (no end-of-image marker): the file is damaged", file.string()));
}

/// Refuses an image whose header declares more than kMaxImageSide pixels a side, or more pixels
/// than the memory budget holds at 16 bytes each (the decoded image and its conversion).
void checkDeclaredSize(const std::vector<uchar>& bytes, const fs::path& file)
{
    const std::optional<cv::Size> size = declaredImageSize(bytes);
    if (!size) return;
    if (size->width > kMaxImageSide || size->height > kMaxImageSide)
        throw FrameError(fmt::format("{}: its header declares a {}x{} image, more than {} pixels a side: the file is damaged",
                                     file.string(), size->width, size->height, kMaxImageSide));
    try {
        requireMemory(16.0 * size->width * size->height, fmt::format("a {}x{} image", size->width, size->height),
                      "is the file damaged?");
    } catch (const InputError& e) {
        throw FrameError(fmt::format("{}: {}", file.string(), e.what()));
    }
}

/// Refuses bytes that are none of the formats RGB-D frames come in (PNG, JPEG, OpenEXR, TIFF,
/// BMP, PNM), or that OpenCV would hand to its DICOM decoder ("DICM" at byte 128), whose library
/// asserts, ending the process, on damaged input (found by FuzzColorImage).
void checkImageFormat(const std::vector<uchar>& bytes, const fs::path& file)
{
    const auto starts = [&bytes](std::string_view magic) {
        return bytes.size() >= magic.size() && std::memcmp(bytes.data(), magic.data(), magic.size()) == 0;
    };
    const bool known = starts("\x89PNG") || starts("\xFF\xD8\xFF") || starts("\x76\x2F\x31\x01") || starts("II*") ||
                       starts("MM") || starts("BM") || (bytes.size() > 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6');
    const bool dicom = bytes.size() >= 132 && std::memcmp(bytes.data() + 128, "DICM", 4) == 0;
    if (!known || dicom) throw FrameError(fmt::format("{}: not a PNG, JPEG, OpenEXR, TIFF, BMP or PNM image", file.string()));
}

/// cv::imdecode of the file's bytes that reports failures as FrameError instead of an empty Mat
/// or cv::Exception, and refuses a truncated JPEG.
cv::Mat readImage(const fs::path& file, int flags)
{
    const std::string path = file.string();
    if (!isFile(file)) throw FrameError(fmt::format("{}: no such file", path));
    const std::vector<uchar> bytes = readBytes(file);
    checkImageFormat(bytes, file);
    checkJpegIsComplete(bytes, file);
    if (bytes.size() >= 4 && std::memcmp(bytes.data(), "\x76\x2f\x31\x01", 4) == 0) checkExrHeader(file);
    checkDeclaredSize(bytes, file);
    cv::Mat image;
    try {
        image = cv::imdecode(bytes, flags);
    } catch (const std::exception& e) {
        // cv::Exception, and what the decoders OpenCV picks by content throw (found by
        // FuzzColorImage: GDCM's, for bytes that look like DICOM)
        throw FrameError(fmt::format("{}: cannot read image: {}", path, e.what()));
    } catch (...) {
        throw FrameError(fmt::format("{}: cannot read image (its decoder failed)", path));
    }
    if (image.empty()) throw FrameError(fmt::format("{}: cannot read image (damaged or unsupported format)", path));
    return image;
}

cv::Mat readPngDepth(const fs::path& file, double pngScale)
{
    constexpr uint16_t kNoReading = 65535;
    // IMREAD_UNCHANGED keeps the bit depth (IMREAD_ANYDEPTH) and the channel count, so that a
    // colour image passed as depth is reported rather than silently converted.
    const cv::Mat raw = readImage(file, cv::IMREAD_UNCHANGED);
    if (raw.type() != CV_16UC1)
        throw FrameError(fmt::format("{}: expected a 16-bit single-channel PNG, got {}", file.string(),
                                     describeMatType(raw)));
    cv::Mat depth;
    raw.convertTo(depth, CV_32FC1, 1.0 / pngScale); // 0 stays 0 = invalid
    // 7-Scenes marks "no reading" with 65535 (58 of redkitchen's 1000 frames, up to 4858 pixels
    // each); kept, it would be a 65 m ray carving free space through the whole volume.
    depth.setTo(0.0f, raw == kNoReading);
    return depth;
}

} // namespace

} // namespace internal

cv::Mat readDepthImage(const std::filesystem::path& file, double pngScale)
{
    if (!(pngScale > 0.0) || !std::isfinite(pngScale))
        throw FrameError(fmt::format("{}: depth scale must be a positive number, got {}", file.string(), pngScale));
    if (internal::lowerExtension(file) == ".exr") return internal::readExrDepth(file);
    return internal::readPngDepth(file, pngScale);
}

cv::Mat readColorImage(const std::filesystem::path& file)
{
    // IMREAD_COLOR always yields 8-bit BGR (grey and 16-bit images are converted).
    const cv::Mat bgr = internal::readImage(file, cv::IMREAD_COLOR);
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return rgb;
}

cv::Mat readLabelImage(const std::filesystem::path& file)
{
    const cv::Mat raw = internal::readImage(file, cv::IMREAD_UNCHANGED);
    if (raw.channels() != 1 || (raw.depth() != CV_16U && raw.depth() != CV_8U))
        throw FrameError(fmt::format("{}: expected an 8- or 16-bit single-channel label image, got {}", file.string(),
                                     internal::describeMatType(raw)));
    cv::Mat ids;
    raw.convertTo(ids, CV_16UC1);
    return ids;
}

void writeDepthExr(const std::filesystem::path& file, const cv::Mat& depthMetres)
{
    const std::string path = file.string();
    if (depthMetres.empty() || depthMetres.type() != CV_32FC1)
        throw InputError(fmt::format("{}: writeDepthExr needs a non-empty CV_32FC1 image", path));
    try {
        Imf::Header header(depthMetres.cols, depthMetres.rows);
        header.compression() = Imf::ZIP_COMPRESSION; // lossless, so a write/read round trip is exact
        header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
        Imf::OutputFile out(path.c_str(), header);
        Imf::FrameBuffer frameBuffer;
        // OutputFile only reads through the slice; the cast is for the API's non-const char*.
        frameBuffer.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(depthMetres.data)),
                                           sizeof(float), depthMetres.step[0]));
        out.setFrameBuffer(frameBuffer);
        out.writePixels(depthMetres.rows);
    } catch (const std::exception& e) {
        throw InputError(fmt::format("{}: cannot write OpenEXR depth: {}", path, e.what()));
    }
}

} // namespace vdbpaint
