#pragma once
/// @file FuzzInput.h
/// @brief What the fuzz targets share: a scratch folder per process for the parsers that take a
/// path, and splitting one input into the contents of several files.
///
/// Every target catches InputError (FrameError included), the documented answer to bad input;
/// any other exception escapes to libFuzzer and is a finding, as are crashes, sanitizer reports,
/// leaks, timeouts and allocations over the memory limit.

#include "vdbpaint/core/MemoryBudget.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>
#include <vector>

namespace vdbpaint::fuzz {

namespace fs = std::filesystem;

/// /tmp/vdbpaint-fuzz-<pid>/, created on first use and removed at exit (not after a crash).
inline const fs::path& scratchDir()
{
    struct Dir {
        fs::path path = fs::temp_directory_path() / ("vdbpaint-fuzz-" + std::to_string(::getpid()));
        Dir() { fs::create_directories(path); }
        ~Dir()
        {
            std::error_code ec;
            fs::remove_all(path, ec);
        }
    };
    static const Dir dir;
    return dir.path;
}

/// Writes @a bytes to @a file (truncating it); returns @a file.
inline fs::path writeFile(const fs::path& file, std::string_view bytes)
{
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return file;
}

/// Writes @a bytes to scratchDir()/@a name; returns its path.
inline fs::path writeScratch(const std::string& name, std::string_view bytes) { return writeFile(scratchDir() / name, bytes); }

inline std::string_view asText(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

/// Splits @a input at the lines "----" into exactly @a n parts (the last keeps any further
/// separators; missing parts are empty), so one input can fill several files.
inline std::vector<std::string> splitParts(std::string_view input, size_t n)
{
    static constexpr std::string_view kSeparator = "\n----\n";
    std::vector<std::string> parts;
    while (parts.size() + 1 < n) {
        const size_t at = input.find(kSeparator);
        if (at == std::string_view::npos) break;
        parts.emplace_back(input.substr(0, at + 1)); // keeps the part's last newline
        input.remove_prefix(at + kSeparator.size());
    }
    parts.emplace_back(input);
    parts.resize(n);
    return parts;
}

/// Writes a 4 x 3 frame's images into @a dir, each unless its name is empty: @a depth (16-bit PNG,
/// 1 m everywhere) and @a color (8-bit PNG), for the reader targets' frames to load.
inline void writeTinyFrame(const fs::path& dir, const std::string& depth, const std::string& color)
{
    fs::create_directories(dir);
    if (!depth.empty()) cv::imwrite((dir / depth).string(), cv::Mat(3, 4, CV_16UC1, cv::Scalar(1000)));
    if (!color.empty()) cv::imwrite((dir / color).string(), cv::Mat(3, 4, CV_8UC3, cv::Scalar(40, 80, 120)));
}


/// A memory budget of 16 MiB, far below fuzz.sh's -rss_limit_mb: what a parser sizes from its
/// input must be refused by the library's own checks (requireMemory) before libFuzzer's limit
/// is hit, and inputs that declare big but acceptable images or reservoirs stay cheap to run.
inline constexpr uint64_t kFuzzMemoryBudget = uint64_t(16) << 20;

/// What every target's LLVMFuzzerInitialize does: silences the library's warnings (readers warn
/// about dropped frames; they would flood the log) and sets kFuzzMemoryBudget.
inline void setUpTarget()
{
    spdlog::set_level(spdlog::level::off);
    setMemoryBudget(kFuzzMemoryBudget);
}

} // namespace vdbpaint::fuzz
