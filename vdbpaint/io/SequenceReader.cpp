#include "vdbpaint/io/SequenceReader.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"
#include "vdbpaint/io/internal/Readers.h"

#include <fmt/format.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <system_error>

namespace vdbpaint {

namespace internal {

std::string lowerExtension(const fs::path& file)
{
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

bool isFile(const fs::path& p)
{
    std::error_code ec;
    return fs::is_regular_file(p, ec);
}

bool isFolder(const fs::path& p)
{
    std::error_code ec;
    return fs::is_directory(p, ec);
}

std::vector<fs::path> listFiles(const fs::path& dir, const std::vector<std::string_view>& extensions)
{
    std::vector<fs::path> files;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        if (!isFile(it->path())) continue;
        const std::string ext = lowerExtension(it->path());
        if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    return files;
}

double depthScale(const SequenceOptions& opts, double layoutDefault)
{
    return opts.depthScale ? *opts.depthScale : layoutDefault;
}

RgbdFrame loadFrame(const fs::path& depthFile, const fs::path& colorFile, double pngScale, Intrinsics intrinsics,
                    const Pose& cameraToWorld)
{
    RgbdFrame frame;
    frame.name = depthFile.string();
    // The two decodes are independent and each single-threaded: side by side they take the
    // time of the slower one (the 16-bit PNG). A damaged depth image is reported before a
    // damaged colour image, whichever fails first.
    std::exception_ptr colorError;
    tbb::parallel_invoke([&] { frame.depth = readDepthImage(depthFile, pngScale); },
                         [&] {
                             try {
                                 if (!colorFile.empty()) frame.color = readColorImage(colorFile);
                             } catch (...) {
                                 colorError = std::current_exception();
                             }
                         });
    if (colorError) std::rethrow_exception(colorError);
    if (!colorFile.empty() && frame.color.size() != frame.depth.size())
        throw FrameError(fmt::format("{}: wrong size {}x{}, depth is {}x{}", colorFile.string(), frame.color.cols,
                                     frame.color.rows, frame.depth.cols, frame.depth.rows));
    intrinsics.width = frame.depth.cols;
    intrinsics.height = frame.depth.rows;
    frame.intrinsics = intrinsics;
    frame.cameraToWorld = cameraToWorld;
    return frame;
}

} // namespace internal

const std::vector<SequenceFormat>& sequenceFormats()
{
    static const std::vector<SequenceFormat> formats = {
        {"7scenes",
         "Microsoft 7-Scenes: frame-NNNNNN.depth.{png|exr}, frame-NNNNNN.color.{jpg|png}, frame-NNNNNN.pose.txt (optional)",
         internal::detectSevenScenes, internal::openSevenScenes},
        {"redwood", "Redwood / ICL-NUIM / Open3D: depth/, image/ or color/, trajectory.log (optional)", internal::detectRedwood,
         internal::openRedwood},
        {"tum", "TUM RGB-D: rgb.txt, depth.txt, groundtruth.txt (optional)", internal::detectTum, internal::openTum},
    };
    return formats;
}

std::unique_ptr<SequenceReader> openSequence(const std::filesystem::path& dir, const SequenceOptions& opts)
{
    const std::string where = dir.string();
    std::error_code ec;
    if (!std::filesystem::exists(dir, ec)) throw InputError(fmt::format("{}: no such folder", where));
    if (!internal::isFolder(dir)) throw InputError(fmt::format("{}: not a folder (expected an RGB-D sequence folder)", where));
    if (opts.depthScale && !(*opts.depthScale > 0.0 && std::isfinite(*opts.depthScale)))
        throw InputError(fmt::format("--depth-scale: must be a positive number, got {}", *opts.depthScale));

    const auto& formats = sequenceFormats();
    const SequenceFormat* chosen = nullptr;
    if (!opts.format.empty()) {
        for (const SequenceFormat& f : formats)
            if (f.name == opts.format) chosen = &f;
        if (!chosen) {
            std::string known;
            for (const SequenceFormat& f : formats) known += (known.empty() ? "" : ", ") + f.name;
            throw InputError(fmt::format("--format: unknown format '{}' (known: {})", opts.format, known));
        }
    } else {
        for (const SequenceFormat& f : formats)
            if (!chosen && f.detect(dir)) chosen = &f;
        if (!chosen) {
            std::string expected;
            for (const SequenceFormat& f : formats) expected += fmt::format("\n  {}: {}", f.name, f.description);
            throw InputError(fmt::format("{}: no known RGB-D sequence layout found; expected one of:{}", where, expected));
        }
    }

    std::unique_ptr<SequenceReader> reader;
    try {
        reader = chosen->open(dir, opts);
    } catch (const std::filesystem::filesystem_error& e) {
        throw InputError(fmt::format("{}: cannot read {} sequence: {}", where, chosen->name, e.what()));
    }
    if (reader->size() == 0)
        throw InputError(fmt::format("{}: no frames found for layout '{}' ({})", where, chosen->name, chosen->description));
    return reader;
}

} // namespace vdbpaint
