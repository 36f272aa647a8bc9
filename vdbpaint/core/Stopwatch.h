#pragma once
/// @file Stopwatch.h
/// @brief Elapsed wall-clock time since a steady_clock time point, for the timings that
/// commands and reports print.

#include <chrono>

namespace vdbpaint {

/// Milliseconds from @a start until now.
inline double millisecondsSince(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// Seconds from @a start until now.
inline double secondsSince(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace vdbpaint
