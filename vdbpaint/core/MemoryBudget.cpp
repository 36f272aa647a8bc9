#include "vdbpaint/core/MemoryBudget.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <string_view>

namespace vdbpaint {

namespace internal {

std::atomic<uint64_t> gMemoryBudget{0};

/// A "Key:   N kB" line of a /proc file, in bytes; 0 when absent.
uint64_t procKibibytes(const char* file, std::string_view key)
{
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);)
        if (line.compare(0, key.size(), key) == 0) return std::stoull(line.substr(key.size())) * 1024;
    return 0;
}

uint64_t addressSpaceLeft()
{
    rlimit limit{};
    if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::numeric_limits<uint64_t>::max();
    const uint64_t mapped = procKibibytes("/proc/self/status", "VmSize:");
    return limit.rlim_cur > mapped ? limit.rlim_cur - mapped : 0;
}

} // namespace internal

void setMemoryBudget(uint64_t bytes) { internal::gMemoryBudget = bytes; }

uint64_t memoryBudgetBytes()
{
    if (const uint64_t set = internal::gMemoryBudget) return set;
    uint64_t available = internal::procKibibytes("/proc/meminfo", "MemAvailable:");
    if (available == 0) available = std::numeric_limits<uint64_t>::max();
    return std::min(available, internal::addressSpaceLeft());
}

uint64_t parseByteSize(const std::string& text, const std::string& what)
{
    size_t used = 0;
    double value = 0.0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    std::string unit = text.substr(used);
    std::transform(unit.begin(), unit.end(), unit.begin(), [](unsigned char c) { return char(std::toupper(c)); });
    static const std::string_view kUnits = "BKMGT";
    const size_t power = unit.empty() ? 0 : kUnits.find(unit[0]);
    const bool unitOk = unit.empty() || (power != std::string_view::npos &&
                                         (unit.size() == 1 || unit.substr(1) == "B" || unit.substr(1) == "IB"));
    if (used == 0 || !unitOk || !std::isfinite(value) || value <= 0.0 || (power == 0 && unit.size() > 1))
        throw InputError(fmt::format("{}: '{}' is not a size (e.g. 512M, 2G, 1.5GiB)", what, text));
    const double bytes = value * std::pow(1024.0, double(power));
    if (bytes < 1.0 || bytes > 1e18) throw InputError(fmt::format("{}: '{}' is out of range", what, text));
    return uint64_t(bytes);
}

std::string formatBytes(double bytes)
{
    static const char* kUnits[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    int unit = 0;
    while (bytes >= 1024.0 && unit < 6) {
        bytes /= 1024.0;
        ++unit;
    }
    if (bytes >= 1024.0) return "more than 1024 EiB";
    return fmt::format(bytes < 10.0 && unit > 0 ? "{:.1f} {}" : "{:.0f} {}", bytes, kUnits[unit]);
}

void requireMemory(double bytes, const std::string& what, const std::string& advice)
{
    const uint64_t budget = memoryBudgetBytes();
    if (std::isfinite(bytes) && bytes <= double(budget)) return;
    const std::string source = internal::gMemoryBudget ? "--max-memory" : "available on this machine";
    throw InputError(fmt::format("{} would need about {}, more than the {} {}; {}", what, formatBytes(bytes),
                                 formatBytes(double(budget)), source, advice));
}

} // namespace vdbpaint
