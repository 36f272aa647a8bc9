#include "vdbpaint/learn/SceneFrame.h"

#include "vdbpaint/core/Error.h"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

namespace vdbpaint {

namespace internal {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;

struct SurfacePoint {
    Eigen::Vector3f normal; ///< unit, world
    float height;           ///< for the floor: up . p, metres (filled once up is known)
    Eigen::Vector3f position; ///< world, metres
};

constexpr int kCubeBins = 17; // odd: a bin is centred on each axis
constexpr int kDirectionBins = 6 * kCubeBins * kCubeBins;

/// The cube-map bin of a unit vector: face (axis, sign) and a 17 x 17 grid on it.
int directionBin(const Eigen::Vector3f& n)
{
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
    const int face = 2 * axis + (n[axis] < 0 ? 1 : 0);
    const float inv = 1.0f / std::abs(n[axis]);
    const float u = n[(axis + 1) % 3] * inv, v = n[(axis + 2) % 3] * inv; // -1..1
    const auto cell = [](float t) { return std::clamp(static_cast<int>((t + 1.0f) * 0.5f * kCubeBins), 0, kCubeBins - 1); };
    return (face * kCubeBins + cell(u)) * kCubeBins + cell(v);
}

Eigen::Vector3f binDirection(int bin)
{
    const int face = bin / (kCubeBins * kCubeBins), iu = (bin / kCubeBins) % kCubeBins, iv = bin % kCubeBins;
    const int axis = face / 2;
    Eigen::Vector3f d;
    d[axis] = (face & 1) ? -1.0f : 1.0f;
    d[(axis + 1) % 3] = (iu + 0.5f) / kCubeBins * 2.0f - 1.0f;
    d[(axis + 2) % 3] = (iv + 0.5f) / kCubeBins * 2.0f - 1.0f;
    return d.normalized();
}

/// Mean of the normals within the cone cos >= @a cosine of @a axis (in order: deterministic);
/// @a axis when there are none.
Eigen::Vector3f meanWithin(const std::vector<SurfacePoint>& points, const Eigen::Vector3f& axis, float cosine)
{
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const SurfacePoint& p : points)
        if (p.normal.dot(axis) >= cosine) sum += p.normal.cast<double>();
    return sum.norm() > 0 ? Eigen::Vector3f(sum.normalized().cast<float>()) : axis;
}

} // namespace internal

Eigen::Vector3f parseUpVector(const std::string& text)
{
    std::array<float, 3> v{};
    std::istringstream in(text);
    char comma = 0;
    bool ok = static_cast<bool>(in >> v[0]) && (in >> comma) && comma == ',' && (in >> v[1]) && (in >> comma) && comma == ',' && (in >> v[2]);
    if (ok) {
        in >> std::ws;
        ok = in.eof();
    }
    const Eigen::Vector3f up(v[0], v[1], v[2]);
    if (!ok || !up.allFinite() || up.norm() == 0.0f)
        throw InputError(fmt::format("up vector '{}': expected three numbers x,y,z, not all 0", text));
    return up.normalized();
}

Eigen::Matrix3d indexToWorldJacobian(const openvdb::math::Transform& xform)
{
    const openvdb::Vec3d w0 = xform.indexToWorld(openvdb::Vec3d(0.0));
    Eigen::Matrix3d jac;
    for (int k = 0; k < 3; ++k) {
        openvdb::Vec3d e(0.0);
        e[k] = 1.0;
        const openvdb::Vec3d c = xform.indexToWorld(e) - w0;
        jac.col(k) = Eigen::Vector3d(c.x(), c.y(), c.z());
    }
    return jac;
}

SceneFrame estimateSceneFrame(const Scene& scene, std::optional<Eigen::Vector3f> givenUp)
{
    using namespace internal;
    if (givenUp && (!givenUp->allFinite() || givenUp->norm() == 0.0f))
        throw InputError("up vector must be finite and non-zero");
    const openvdb::math::Transform& xform = *scene.transform();
    if (!xform.isLinear()) throw InputError("scene frame: the scene's transform is not linear");

    // Jacobian of index -> world; world normals are J^-T times index gradients.
    const Eigen::Matrix3f normalMap = indexToWorldJacobian(xform).inverse().transpose().cast<float>();
    const float halfVoxel = static_cast<float>(0.5 * scene.voxelSize());

    // 1. Surface voxels, leaf by leaf, each task with its own accessor for the neighbours.
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    std::vector<std::vector<SurfacePoint>> perLeaf(leaves.leafCount());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](const tbb::blocked_range<size_t>& range) {
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(scene.sdf->tree());
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const FloatLeaf& leaf = leaves.leaf(i);
            for (auto it = leaf.cbeginValueOn(); it; ++it) {
                const float s0 = *it;
                if (!(std::abs(s0) < halfVoxel)) continue;
                const openvdb::Coord ijk = it.getCoord();
                Eigen::Vector3f g;
                for (int a = 0; a < 3; ++a) {
                    openvdb::Coord lo = ijk, hi = ijk;
                    lo[a] -= 1;
                    hi[a] += 1;
                    float sLo = 0.0f, sHi = 0.0f;
                    const bool onLo = acc.probeValue(lo, sLo), onHi = acc.probeValue(hi, sHi);
                    g[a] = onLo && onHi ? 0.5f * (sHi - sLo) : onHi ? sHi - s0 : onLo ? s0 - sLo : 0.0f;
                }
                const Eigen::Vector3f gw = normalMap * g;
                const float len = gw.norm();
                if (!(len > 1e-6f * halfVoxel)) continue;
                const openvdb::Vec3d p = xform.indexToWorld(ijk);
                perLeaf[i].push_back({gw / len, 0.0f, Eigen::Vector3f(float(p.x()), float(p.y()), float(p.z()))});
            }
        }
    });
    std::vector<SurfacePoint> points;
    for (const auto& v : perLeaf) points.insert(points.end(), v.begin(), v.end());
    perLeaf.clear();

    SceneFrame frame;
    frame.surfaceVoxels = points.size();
    if (givenUp) {
        frame.up = givenUp->normalized();
    } else {
        if (points.empty()) throw InputError("cannot estimate the up vector: the scene has no surface voxel");
        // 2. Up from the cube-map histogram of the normals.
        std::vector<int64_t> counts(kDirectionBins, 0);
        for (const SurfacePoint& p : points) ++counts[directionBin(p.normal)];
        std::vector<int> occupied;
        std::vector<Eigen::Vector3f> dirs(kDirectionBins);
        for (int b = 0; b < kDirectionBins; ++b) {
            dirs[b] = binDirection(b);
            if (counts[b]) occupied.push_back(b);
        }
        const float cosFacing = std::cos(15.0f * float(M_PI) / 180.0f), sinPerpendicular = std::sin(15.0f * float(M_PI) / 180.0f);
        std::vector<int64_t> score(kDirectionBins, 0);
        tbb::parallel_for(0, kDirectionBins, [&](int a) {
            int64_t s = 0;
            for (int b : occupied) {
                const float c = dirs[a].dot(dirs[b]);
                if (c >= cosFacing) s += 2 * counts[b];
                else if (std::abs(c) <= sinPerpendicular) s += counts[b];
            }
            score[a] = s;
        });
        const int best = static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
        Eigen::Vector3f up = meanWithin(points, dirs[best], cosFacing);
        up = meanWithin(points, up, std::cos(10.0f * float(M_PI) / 180.0f));
        frame.up = up;
        frame.upEstimated = true;
    }

    // 3. Floor height along up.
    if (points.empty()) return frame;
    const float cosFacing = std::cos(15.0f * float(M_PI) / 180.0f);
    float lowest = std::numeric_limits<float>::max();
    std::vector<float> heights;
    for (SurfacePoint& p : points) {
        p.height = frame.up.dot(p.position);
        lowest = std::min(lowest, p.height);
        if (p.normal.dot(frame.up) >= cosFacing) heights.push_back(p.height);
    }
    if (heights.empty()) {
        frame.floorHeight = lowest;
        return frame;
    }
    const double bin = scene.voxelSize();
    const float hMin = *std::min_element(heights.begin(), heights.end());
    const float hMax = *std::max_element(heights.begin(), heights.end());
    const int bins = static_cast<int>(std::floor((double(hMax) - hMin) / bin)) + 1;
    const auto binOf = [&](float h) { return std::clamp(static_cast<int>(std::floor((double(h) - hMin) / bin)), 0, bins - 1); };
    std::vector<int64_t> count(bins, 0);
    for (float h : heights) ++count[binOf(h)];
    const auto support = [&](int b) {
        int64_t s = count[b];
        if (b > 0) s += count[b - 1];
        if (b + 1 < bins) s += count[b + 1];
        return s;
    };
    int64_t largest = 0;
    for (int b = 0; b < bins; ++b) largest = std::max(largest, support(b));
    int floorBin = 0;
    while (4 * support(floorBin) < largest) ++floorBin;
    while (floorBin + 1 < bins && count[floorBin + 1] > count[floorBin]) ++floorBin;
    double sum = 0.0;
    int64_t n = 0;
    for (float h : heights)
        if (std::abs(binOf(h) - floorBin) <= 1) {
            sum += h;
            ++n;
        }
    frame.floorHeight = static_cast<float>(sum / double(n));
    return frame;
}

} // namespace vdbpaint
