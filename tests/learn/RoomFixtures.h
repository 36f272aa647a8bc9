#pragma once
// Analytic rooms for the learning tests: the exact signed distance of an open or closed box seen
// from inside, with solid blocks on the floor, built voxel by voxel.
#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

namespace vdbpaint::test {

constexpr double kVoxel = 0.02, kTrunc = 0.04;

struct Block {
    Eigen::Vector3d lo, hi; ///< room coordinates, metres
};

/// Signed distance (positive outside) of an axis-aligned box.
inline double boxOutside(const Eigen::Vector3d& q, const Block& b)
{
    const Eigen::Vector3d d = (b.lo - q).cwiseMax(q - b.hi);
    return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
}

/// A room of @a size metres (floor, four walls, a ceiling at size.z when @a ceiling) with @a blocks
/// standing in it, room coordinates q = rotation^T (p - origin): the floor is q.z = 0, up is
/// rotation * e_z.
inline Scene room(const Eigen::Vector3d& size, const std::vector<Block>& blocks, const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity(),
                  const Eigen::Vector3d& origin = Eigen::Vector3d::Zero(), bool ceiling = false)
{
    Scene scene(kVoxel, kTrunc);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? size.x() + kTrunc : -kTrunc, (c & 2) ? size.y() + kTrunc : -kTrunc, (c & 4) ? size.z() + (ceiling ? kTrunc : 0.0) : -kTrunc);
        const Eigen::Vector3d p = origin + rotation * corner;
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    for (int i = int(std::floor(lo.x() / kVoxel)); i <= int(std::ceil(hi.x() / kVoxel)); ++i)
        for (int j = int(std::floor(lo.y() / kVoxel)); j <= int(std::ceil(hi.y() / kVoxel)); ++j)
            for (int k = int(std::floor(lo.z() / kVoxel)); k <= int(std::ceil(hi.z() / kVoxel)); ++k) {
                const Eigen::Vector3d q = rotation.transpose() * (Eigen::Vector3d(i, j, k) * kVoxel - origin);
                if (q.z() > size.z() + (ceiling ? kTrunc : 0.0) || (q.array() < -kTrunc).any() || q.x() > size.x() + kTrunc || q.y() > size.y() + kTrunc) continue;
                double s = std::min({q.x(), size.x() - q.x(), q.y(), size.y() - q.y(), q.z(), ceiling ? size.z() - q.z() : 1e9});
                for (const Block& b : blocks) s = std::min(s, boxOutside(q, b));
                if (!(std::abs(s) < kTrunc)) continue;
                sdf.setValue({i, j, k}, float(s));
                weight.setValue({i, j, k}, 1.0f);
                color.setValue({i, j, k}, openvdb::Vec3f(0.5f));
            }
    return scene;
}

} // namespace vdbpaint::test
