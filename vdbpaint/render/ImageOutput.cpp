#include "vdbpaint/render/ImageOutput.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vdbpaint {

void writeImage(const std::filesystem::path& file, const cv::Mat& image)
{
    cv::Mat out = image;
    if (image.type() == CV_8UC3) cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
    std::vector<uchar> bytes;
    bool ok = false;
    try {
        ok = cv::imencode(file.extension().string(), out, bytes);
    } catch (const cv::Exception& e) {
        throw InputError(fmt::format("{}: cannot encode image: {}", file.string(), e.what()));
    }
    if (!ok) throw InputError(fmt::format("{}: cannot encode image with this extension", file.string()));
    writeFileAtomically(file, [&](std::ostream& s) { s.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size())); });
}

void writeDepth(const std::filesystem::path& file, const cv::Mat& depthMetres)
{
    const std::filesystem::path tmp = temporaryPathFor(file);
    try {
        writeDepthExr(tmp, depthMetres);
    } catch (const std::exception& e) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw InputError(fmt::format("{}: cannot write depth: {}", file.string(), e.what()));
    }
    commitTemporary(tmp, file);
}

} // namespace vdbpaint
