#include "vdbpaint/learn/BaselineFeatures.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vdbpaint {

namespace internal {

constexpr float kBaselineNaN = std::numeric_limits<float>::quiet_NaN();

/// Uniform integer in [0, n) (n > 0): the same on every standard library.
inline int uniformInt(std::mt19937& rng, int n) { return static_cast<int>(rng() % static_cast<uint32_t>(n)); }
/// Uniform in [-1, 1].
inline double uniformSigned(std::mt19937& rng) { return double(rng() >> 8) / double((1u << 24) - 1) * 2.0 - 1.0; }

} // namespace internal

using namespace internal;

// ---------------------------------------------------------------------------------------------
// BoxColourDifference

namespace {
const BoxPairParams& checked(const BoxPairParams& p)
{
    if (p.pairs < 1) throw InputError(fmt::format("box features: {} pairs, need >= 1", p.pairs));
    if (p.patchSize < 3 || p.patchSize > 31) throw InputError(fmt::format("box features: patch size {} must be 3..31", p.patchSize));
    if (!(p.pixelSize > 0.0) || !std::isfinite(p.pixelSize)) throw InputError("box features: pixel size must be positive");
    if (p.maxBoxSide < 1 || p.maxBoxSide > p.patchSize) throw InputError("box features: box side must be 1..patch size");
    return p;
}
const ProbeParams& checked(const ProbeParams& p)
{
    if (p.probes < 1) throw InputError(fmt::format("probe features: {} probes, need >= 1", p.probes));
    if (!(p.extent > 0.0) || !std::isfinite(p.extent)) throw InputError("probe features: extent must be positive");
    return p;
}
} // namespace

BoxColourDifference::BoxColourDifference(const Scene& scene, const SceneFrame& frame, BoxPairParams params)
    : VoxelFeatures(scene, frame, 0.5 * (checked(params).patchSize - 1) * params.pixelSize * std::sqrt(2.0), ChannelKind::Rgb),
      mParams(params)
{
    const int r = params.patchSize;
    const float h = 0.5f * float(r - 1);
    const float step = static_cast<float>(params.pixelSize / scene.voxelSize());
    for (int row = 0; row < r; ++row)
        for (int col = 0; col < r; ++col) {
            mU.push_back((float(col) - h) * step);
            mV.push_back((float(row) - h) * step);
        }
    std::mt19937 rng(params.seed);
    const auto box = [&] {
        const int w = 1 + uniformInt(rng, params.maxBoxSide), hgt = 1 + uniformInt(rng, params.maxBoxSide);
        const int c0 = uniformInt(rng, r - w + 1), r0 = uniformInt(rng, r - hgt + 1);
        return Box{c0, r0, c0 + w, r0 + hgt};
    };
    for (int i = 0; i < params.pairs; ++i) {
        Pair p;
        p.a = box();
        p.b = box();
        p.channel = uniformInt(rng, 3);
        mPairs.push_back(p);
    }
}

void BoxColourDifference::leafFeatures(const LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const
{
    const int r = mParams.patchSize, pixels = r * r, stride = r + 1;
    const int pairs = mParams.pairs;
    const openvdb::Vec3f* const* table = nb.channels.data();
    std::vector<int> cell(pixels), off(pixels);
    // Integral images (r+1)^2 of the 3 channels and of the valid count, NaN pixels as 0.
    std::vector<float> sum(size_t(stride) * stride * 4, 0.0f);
    for (size_t j = 0; j < count; ++j) {
        const int n = offsets[j];
        float* row = rows[j];
        Eigen::Vector3f normal;
        if (!geometry(nb, n, normal, row + pairs)) {
            std::fill(row, row + pairs, kBaselineNaN);
            continue;
        }
        Eigen::Vector3f x0, y0;
        initialPatchAxes(normal, x0, y0);
        locateOnPlane(nb, localCentre(nb, n), x0, y0, mU.data(), mV.data(), pixels, cell.data(), off.data());
        for (int y = 0; y < r; ++y) {
            float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
            for (int x = 0; x < r; ++x) {
                const int p = y * r + x;
                const openvdb::Vec3f& c = table[cell[p]][off[p]];
                const bool ok = c[0] == c[0];
                acc[0] += ok ? c[0] : 0.0f;
                acc[1] += ok ? c[1] : 0.0f;
                acc[2] += ok ? c[2] : 0.0f;
                acc[3] += ok ? 1.0f : 0.0f;
                float* dst = &sum[(size_t(y + 1) * stride + (x + 1)) * 4];
                const float* above = &sum[(size_t(y) * stride + (x + 1)) * 4];
                for (int k = 0; k < 4; ++k) dst[k] = above[k] + acc[k];
            }
        }
        const auto boxSum = [&](const Box& b, int k) {
            const auto at = [&](int x, int y) { return sum[(size_t(y) * stride + x) * 4 + k]; };
            return at(b.col1, b.row1) - at(b.col0, b.row1) - at(b.col1, b.row0) + at(b.col0, b.row0);
        };
        for (int i = 0; i < pairs; ++i) {
            const Pair& pr = mPairs[i];
            const float na = boxSum(pr.a, 3), nbx = boxSum(pr.b, 3);
            row[i] = na > 0.5f && nbx > 0.5f ? boxSum(pr.a, pr.channel) / na - boxSum(pr.b, pr.channel) / nbx : kBaselineNaN;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Probes

ProbeFeatures::ProbeFeatures(const Scene& scene, const SceneFrame& frame, const ProbeParams& params, ChannelKind kind)
    : VoxelFeatures(scene, frame, 0.5 * checked(params).extent, kind), mParams(params)
{
    std::mt19937 rng(params.seed);
    const double half = 0.5 * params.extent / scene.voxelSize();
    for (int i = 0; i < params.probes; ++i) {
        openvdb::Coord o;
        for (int k = 0; k < 3; ++k) o[k] = static_cast<int>(std::lround(uniformSigned(rng) * half));
        mOffsets.push_back(o);
    }
}

void ProbeFeatures::probe(const LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows, int channels) const
{
    const int probes = mParams.probes;
    const openvdb::Vec3f* const* table = nb.channels.data();
    for (size_t j = 0; j < count; ++j) {
        const int n = offsets[j];
        float* row = rows[j];
        const openvdb::Coord centre = nb.centreVoxel(n);
        const int cx = centre.x(), cy = centre.y(), cz = centre.z();
        for (int i = 0; i < probes; ++i) {
            const openvdb::Coord& o = mOffsets[i];
            const int x = cx + o.x(), y = cy + o.y(), z = cz + o.z();
            const openvdb::Vec3f& c = table[nb.index(x, y, z)][LeafNeighbourhood::offset(x, y, z)];
            for (int k = 0; k < channels; ++k) row[i * channels + k] = c[k];
        }
        Eigen::Vector3f normal;
        geometry(nb, n, normal, row + probes * channels);
    }
}

ColourProbe::ColourProbe(const Scene& scene, const SceneFrame& frame, ProbeParams params)
    : ProbeFeatures(scene, frame, params, ChannelKind::Rgb)
{
}

void ColourProbe::leafFeatures(const LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const
{
    probe(nb, offsets, count, rows, 3);
}

DepthProbe::DepthProbe(const Scene& scene, const SceneFrame& frame, ProbeParams params)
    : ProbeFeatures(scene, frame, params, ChannelKind::Sdf)
{
}

void DepthProbe::leafFeatures(const LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const
{
    probe(nb, offsets, count, rows, 1);
}

} // namespace vdbpaint
