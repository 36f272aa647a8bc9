#include "vdbpaint/render/ImageOutput.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"
#include "vdbpaint/io/ImageFile.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace vdbpaint {

void writeImage(const std::filesystem::path& file, const cv::Mat& image)
{
    if (image.type() != CV_8UC3) return writeImageFile(file, image);
    cv::Mat bgr;
    cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
    writeImageFile(file, bgr);
}

void writeDepth(const std::filesystem::path& file, const cv::Mat& depthMetres)
{
    TemporaryFile tmp(file);
    try {
        writeDepthExr(tmp.path(), depthMetres);
    } catch (const std::exception& e) {
        throw InputError(fmt::format("{}: cannot write depth: {}", file.string(), e.what()));
    }
    tmp.commit();
}

} // namespace vdbpaint
