#include "vdbpaint/learn/SceneFrame.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/SdfGradient.h"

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


struct SurfacePoint {
    Eigen::Vector3f normal; ///< unit, world
    float height;           ///< for the floor: up . p, metres (filled once up is known)
    Eigen::Vector3f position; ///< world, metres
};

constexpr int kCubeBins = 17; // odd: a bin is centred on each axis
constexpr int kDirectionBins = 6 * kCubeBins * kCubeBins;
/// A normal within this angle (degrees) of a direction faces it: a floor or table top for up.
constexpr float kFacingDegrees = 15.0f;
/// A normal within this angle (degrees) of perpendicular to a direction is a wall for it.
constexpr float kPerpendicularDegrees = 15.0f;
/// The narrower cone (degrees) of the second refinement of up.
constexpr float kRefineDegrees = 10.0f;

float cosDegrees(float degrees) { return std::cos(degrees * openvdb::math::pi<float>() / 180.0f); }
float sinDegrees(float degrees) { return std::sin(degrees * openvdb::math::pi<float>() / 180.0f); }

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

/// 1. The surface voxels of @a scene (file comment of SceneFrame.h), in leaf order.
std::vector<SurfacePoint> surfacePoints(const Scene& scene)
{
    const openvdb::math::Transform& xform = *scene.transform();
    // Jacobian of index -> world; world normals are J^-T times index gradients.
    const Eigen::Matrix3f normalMap = indexToWorldJacobian(xform).inverse().transpose().cast<float>();
    const float halfVoxel = static_cast<float>(0.5 * scene.voxelSize());

    // Leaf by leaf, each task with its own accessor for the neighbours.
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    std::vector<std::vector<SurfacePoint>> perLeaf(leaves.leafCount());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](const tbb::blocked_range<size_t>& range) {
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(scene.sdf->tree());
        for (size_t i = range.begin(); i < range.end(); ++i) {
            for (auto it = leaves.leaf(i).cbeginValueOn(); it; ++it) {
                if (!(std::abs(*it) < halfVoxel)) continue;
                const openvdb::Coord ijk = it.getCoord();
                const openvdb::Vec3f g = bandSdfGradient(acc, ijk, *it);
                const Eigen::Vector3f gw = normalMap * Eigen::Vector3f(g.x(), g.y(), g.z());
                const float len = gw.norm();
                if (!(len > 1e-6f * halfVoxel)) continue;
                const openvdb::Vec3d p = xform.indexToWorld(ijk);
                perLeaf[i].push_back({gw / len, 0.0f, Eigen::Vector3f(float(p.x()), float(p.y()), float(p.z()))});
            }
        }
    });
    std::vector<SurfacePoint> points;
    for (const auto& v : perLeaf) points.insert(points.end(), v.begin(), v.end());
    return points;
}

/// 2. Up from the cube-map histogram of the normals of @a points (not empty).
Eigen::Vector3f estimateUp(const std::vector<SurfacePoint>& points)
{
    std::vector<int64_t> counts(kDirectionBins, 0);
    for (const SurfacePoint& p : points) ++counts[directionBin(p.normal)];
    std::vector<int> occupied;
    std::vector<Eigen::Vector3f> dirs(kDirectionBins);
    for (int b = 0; b < kDirectionBins; ++b) {
        dirs[b] = binDirection(b);
        if (counts[b]) occupied.push_back(b);
    }
    const float cosFacing = cosDegrees(kFacingDegrees), sinPerpendicular = sinDegrees(kPerpendicularDegrees);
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
    const Eigen::Vector3f up = meanWithin(points, dirs[best], cosFacing);
    return meanWithin(points, up, cosDegrees(kRefineDegrees));
}

/// 3. The floor height along @a up of @a points (not empty; fills their heights), in bins of
/// @a bin metres centred on the lowest upward-facing height: surface voxels of a level floor lie
/// on the voxel lattice, and bins centred on it (not bounded by it) give the same floor for any
/// translation of the grid.
float estimateFloorHeight(std::vector<SurfacePoint>& points, const Eigen::Vector3f& up, double bin)
{
    const float cosFacing = cosDegrees(kFacingDegrees);
    float lowest = std::numeric_limits<float>::max();
    std::vector<float> heights;
    for (SurfacePoint& p : points) {
        p.height = up.dot(p.position);
        lowest = std::min(lowest, p.height);
        if (p.normal.dot(up) >= cosFacing) heights.push_back(p.height);
    }
    if (heights.empty()) return lowest;
    const float hMin = *std::min_element(heights.begin(), heights.end());
    const float hMax = *std::max_element(heights.begin(), heights.end());
    const int bins = static_cast<int>(std::floor((double(hMax) - hMin) / bin + 0.5)) + 1;
    const auto binOf = [&](float h) { return std::clamp(static_cast<int>(std::floor((double(h) - hMin) / bin + 0.5)), 0, bins - 1); };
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
    return static_cast<float>(sum / double(n));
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
    if (!scene.transform()->isLinear()) throw InputError("scene frame: the scene's transform is not linear");

    std::vector<SurfacePoint> points = surfacePoints(scene);
    SceneFrame frame;
    frame.surfaceVoxels = points.size();
    if (givenUp) {
        frame.up = givenUp->normalized();
    } else {
        if (points.empty()) throw InputError("cannot estimate the up vector: the scene has no surface voxel");
        frame.up = estimateUp(points);
        frame.upEstimated = true;
    }
    if (!points.empty()) frame.floorHeight = estimateFloorHeight(points, frame.up, scene.voxelSize());
    return frame;
}

} // namespace vdbpaint
