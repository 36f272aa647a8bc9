#include "vdbpaint/io/ImageFile.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <vector>

namespace vdbpaint {

void writeImageFile(const std::filesystem::path& file, const cv::Mat& image)
{
    std::vector<uchar> bytes;
    bool ok = false;
    try {
        ok = cv::imencode(file.extension().string(), image, bytes);
    } catch (const cv::Exception& e) {
        throw InputError(fmt::format("{}: cannot encode image: {}", file.string(), e.what()));
    }
    if (!ok) throw InputError(fmt::format("{}: cannot encode image with this extension", file.string()));
    writeFileAtomically(file, [&](std::ostream& s) { s.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size())); });
}

} // namespace vdbpaint
