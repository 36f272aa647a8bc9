#pragma once
/// @file FusionRecord.h
/// @brief Internal: a voxel's weight and colour as the integrator keeps them while it fuses.
/// Not part of the public API; include TsdfIntegrator.h instead.
///
/// One int64 of four 16-bit lanes: weight x kWeightScale and red, green, blue x 65535 (0..1),
/// 8 bytes a voxel against the 16 of the Scene's float weight and Vec3f colour, so the update
/// moves fewer bytes; TsdfIntegrator::flush() writes them to the Scene's grids. 16 bits hold the
/// weight to 1/256 and a colour average to 1/257 of an 8-bit step.

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cstdint>

namespace vdbpaint::internal {

constexpr float kWeightScale = 256.0f;
constexpr float kColorScale = 257.0f; ///< 8-bit value -> record units (255 -> 65535)
constexpr float kLargestWeight = 65535.0f / kWeightScale;

inline int64_t packRecord(float weight, const openvdb::Vec3f& color)
{
    const auto lane = [](float v) { return uint64_t(std::clamp(v + 0.5f, 0.0f, 65535.0f)); };
    return int64_t(lane(weight * kWeightScale) | lane(color[0] * 65535.0f) << 16 | lane(color[1] * 65535.0f) << 32 |
                   lane(color[2] * 65535.0f) << 48);
}
inline float recordWeight(int64_t record) { return float(uint64_t(record) & 0xFFFF) * (1.0f / kWeightScale); }
inline openvdb::Vec3f recordColor(int64_t record)
{
    const uint64_t r = uint64_t(record);
    return openvdb::Vec3f(float((r >> 16) & 0xFFFF), float((r >> 32) & 0xFFFF), float(r >> 48)) * (1.0f / 65535.0f);
}

} // namespace vdbpaint::internal
