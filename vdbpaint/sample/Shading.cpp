#include "vdbpaint/sample/internal/Shading.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace vdbpaint::sample::internal {

namespace {

uint64_t splitMix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

double latticeValue(int64_t x, int64_t y, int64_t z)
{
    const uint64_t h = splitMix64(splitMix64(splitMix64(uint64_t(x)) ^ uint64_t(y)) ^ uint64_t(z));
    return double(h >> 11) * 0x1.0p-53;
}

/// Smooth value noise in 0..1 with unit feature size.
double valueNoise(const Eigen::Vector3d& q)
{
    const Eigen::Vector3d cell = q.array().floor();
    const Eigen::Vector3d f = q - cell;
    const Eigen::Vector3d w = f.array() * f.array() * (3.0 - 2.0 * f.array());
    const auto x = int64_t(cell.x()), y = int64_t(cell.y()), z = int64_t(cell.z());
    double sum = 0;
    for (int corner = 0; corner < 8; ++corner) {
        const int dx = corner & 1, dy = (corner >> 1) & 1, dz = corner >> 2;
        const double weight = (dx ? w.x() : 1 - w.x()) * (dy ? w.y() : 1 - w.y()) * (dz ? w.z() : 1 - w.z());
        sum += weight * latticeValue(x + dx, y + dy, z + dz);
    }
    return sum;
}

} // namespace

Eigen::Vector3f albedo(const Primitive& p, const Eigen::Vector3d& q)
{
    const Texture& t = p.texture;
    switch (t.pattern) {
    case Pattern::Plain: return p.color;
    case Pattern::Checker: {
        const Eigen::Vector3d cell = (q / t.scale).array().floor();
        return (int64_t(cell.sum()) & 1) ? t.color2 : p.color;
    }
    case Pattern::Stripes: return (int64_t(std::floor(2.0 * q[t.axis] / t.scale)) & 1) ? t.color2 : p.color;
    case Pattern::Noise: {
        const Eigen::Vector3d s = q / t.scale;
        const double n = 0.65 * valueNoise(s) + 0.35 * valueNoise(2.0 * s + Eigen::Vector3d(17.3, 5.1, 9.7));
        return (p.color * float(1.0 + t.amplitude * (2.0 * n - 1.0))).cwiseMax(0.0f).cwiseMin(1.0f);
    }
    }
    return p.color;
}

float shading(const Eigen::Vector3d& normal)
{
    static const Eigen::Vector3d toLight = Eigen::Vector3d(0.35, 0.25, 1.0).normalized();
    return float(0.55 + 0.45 * std::max(0.0, normal.dot(toLight)));
}

} // namespace vdbpaint::sample::internal
