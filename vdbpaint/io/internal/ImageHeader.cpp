#include "vdbpaint/io/internal/ImageHeader.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>

namespace vdbpaint::internal {

namespace {

uint32_t bigEndian(const std::vector<uchar>& b, size_t at, int bytes)
{
    uint32_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | b[at + size_t(i)];
    return v;
}

int32_t littleEndian32(const std::vector<uchar>& b, size_t at)
{
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | b[at + size_t(i)];
    int32_t s;
    std::memcpy(&s, &v, 4);
    return s;
}

/// PNG: the IHDR chunk comes first, width and height big-endian at bytes 16 and 20.
std::optional<cv::Size> pngSize(const std::vector<uchar>& b)
{
    if (b.size() < 24) return std::nullopt;
    return cv::Size(int(std::min<uint32_t>(bigEndian(b, 16, 4), INT32_MAX)), int(std::min<uint32_t>(bigEndian(b, 20, 4), INT32_MAX)));
}

/// JPEG: the first start-of-frame segment (SOF0..SOF15 but DHT, JPG and DAC) holds height, width.
std::optional<cv::Size> jpegSize(const std::vector<uchar>& b)
{
    size_t at = 2;
    while (at + 9 <= b.size() && b[at] == 0xFF) {
        const uchar marker = b[at + 1];
        if (marker == 0xFF) { // fill byte
            ++at;
            continue;
        }
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) { // no length
            at += 2;
            continue;
        }
        if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
            return cv::Size(int(bigEndian(b, at + 7, 2)), int(bigEndian(b, at + 5, 2)));
        if (marker == 0xDA) return std::nullopt; // image data before any frame header
        at += 2 + bigEndian(b, at + 2, 2);
    }
    return std::nullopt;
}

/// OpenEXR: after the magic number and version, attributes "name\0type\0" + int32 size + value,
/// until an empty name; dataWindow is a box2i (xMin, yMin, xMax, yMax).
std::optional<cv::Size> exrSize(const std::vector<uchar>& b)
{
    size_t at = 8;
    while (at < b.size() && b[at] != 0) {
        const size_t nameEnd = std::find(b.begin() + long(at), b.end(), uchar(0)) - b.begin();
        const size_t typeEnd = std::find(b.begin() + long(std::min(nameEnd + 1, b.size())), b.end(), uchar(0)) - b.begin();
        if (typeEnd + 4 >= b.size()) return std::nullopt;
        const std::string name(b.begin() + long(at), b.begin() + long(nameEnd));
        const int32_t size = littleEndian32(b, typeEnd + 1);
        const size_t value = typeEnd + 5;
        if (size < 0 || value + size_t(size) > b.size()) return std::nullopt;
        if (name == "dataWindow" && size == 16) {
            const int64_t w = int64_t(littleEndian32(b, value + 8)) - littleEndian32(b, value) + 1;
            const int64_t h = int64_t(littleEndian32(b, value + 12)) - littleEndian32(b, value + 4) + 1;
            return cv::Size(int(std::clamp<int64_t>(w, 0, INT32_MAX)), int(std::clamp<int64_t>(h, 0, INT32_MAX)));
        }
        at = value + size_t(size);
    }
    return std::nullopt;
}

} // namespace

std::optional<cv::Size> declaredImageSize(const std::vector<uchar>& bytes)
{
    static const uchar kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    static const uchar kExr[4] = {0x76, 0x2F, 0x31, 0x01};
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0) return pngSize(bytes);
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return jpegSize(bytes);
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), kExr, 4) == 0) return exrSize(bytes);
    return std::nullopt;
}

} // namespace vdbpaint::internal
