#pragma once
/// @file Column.h
/// @brief Internal: a brick column of 4 voxels (or 4 pixels) in one SIMD register.
/// Not part of the public API; include TsdfIntegrator.h instead.
///
/// GCC and Clang vector extensions: SSE on x86-64, NEON on ARM; comparisons give lane masks and
/// the loops select with them instead of branching.

#include "vdbpaint/fusion/internal/Bricks.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <cstdint>
#include <cstring>

namespace vdbpaint::internal {

static_assert(kBrickDim == 4, "a brick column is one 4-lane register");
using Column = float __attribute__((vector_size(16)));
using ColumnMask = int32_t __attribute__((vector_size(16))); ///< lanes -1 (true) or 0
using ColumnIndex = int32_t __attribute__((vector_size(16)));
constexpr Column kColumnIndex = {0.0f, 1.0f, 2.0f, 3.0f}; ///< each lane's position in the column

inline Column columnMin(Column a, Column b) { return a < b ? a : b; }
inline Column columnMax(Column a, Column b) { return a > b ? a : b; }
inline Column loadColumn(const float* p)
{
    Column c;
    std::memcpy(&c, p, sizeof c);
    return c;
}
inline void storeColumn(float* p, Column c) { std::memcpy(p, &c, sizeof c); }

/// Bit i set where lane i is true.
inline unsigned laneBits(ColumnMask m)
{
#if defined(__SSE__)
    return static_cast<unsigned>(_mm_movemask_ps(reinterpret_cast<__m128>(m))); // one instruction, not four extracts
#else
    return unsigned(m[0] & 1) | unsigned(m[1] & 2) | unsigned(m[2] & 4) | unsigned(m[3] & 8);
#endif
}

} // namespace vdbpaint::internal
