#pragma once
/// @file UniformBelow.h
/// @brief Internal: the simulated users' draws. Not part of the public API.

#include <cstdint>
#include <limits>
#include <random>

namespace vdbpaint::internal {

/// Uniform in 0..n-1 by rejection: unlike std::uniform_int_distribution, the same on every
/// standard library, so a seed gives the same strokes everywhere.
inline uint64_t uniformBelow(std::mt19937_64& rng, uint64_t n)
{
    const uint64_t max = std::numeric_limits<uint64_t>::max();
    const uint64_t limit = max - max % n; // a multiple of n
    uint64_t x;
    do x = rng();
    while (x >= limit);
    return x % n;
}

} // namespace vdbpaint::internal
