#pragma once
// Analytic rooms for the learning tests: the exact signed distance of an open or closed box seen
// from inside, with solid blocks on the floor, built voxel by voxel.
#include "vdbpaint/scene/Scene.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

namespace vdbpaint::test {

constexpr double kRoomVoxel = 0.02, kRoomTrunc = 0.04;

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
    Scene scene(kRoomVoxel, kRoomTrunc);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? size.x() + kRoomTrunc : -kRoomTrunc, (c & 2) ? size.y() + kRoomTrunc : -kRoomTrunc, (c & 4) ? size.z() + (ceiling ? kRoomTrunc : 0.0) : -kRoomTrunc);
        const Eigen::Vector3d p = origin + rotation * corner;
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    for (int i = int(std::floor(lo.x() / kRoomVoxel)); i <= int(std::ceil(hi.x() / kRoomVoxel)); ++i)
        for (int j = int(std::floor(lo.y() / kRoomVoxel)); j <= int(std::ceil(hi.y() / kRoomVoxel)); ++j)
            for (int k = int(std::floor(lo.z() / kRoomVoxel)); k <= int(std::ceil(hi.z() / kRoomVoxel)); ++k) {
                const Eigen::Vector3d q = rotation.transpose() * (Eigen::Vector3d(i, j, k) * kRoomVoxel - origin);
                if (q.z() > size.z() + (ceiling ? kRoomTrunc : 0.0) || (q.array() < -kRoomTrunc).any() || q.x() > size.x() + kRoomTrunc || q.y() > size.y() + kRoomTrunc) continue;
                double s = std::min({q.x(), size.x() - q.x(), q.y(), size.y() - q.y(), q.z(), ceiling ? size.z() - q.z() : 1e9});
                for (const Block& b : blocks) s = std::min(s, boxOutside(q, b));
                if (!(std::abs(s) < kRoomTrunc)) continue;
                sdf.setValue({i, j, k}, float(s));
                weight.setValue({i, j, k}, 1.0f);
                color.setValue({i, j, k}, openvdb::Vec3f(0.5f));
            }
    return scene;
}

} // namespace vdbpaint::test
