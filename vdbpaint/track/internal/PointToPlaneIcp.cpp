#include "vdbpaint/track/internal/PointToPlaneIcp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

namespace vdbpaint::internal {

namespace {

/// The upper triangle of J^T W J (21), J^T W r (6), the squared residuals and the count.
constexpr int kSumSize = 21 + 6 + 2;
using PartialSum = std::array<double, kSumSize>;

/// A step smaller than this (radians and metres) ends a level's iterations.
constexpr double kConvergedStep = 1e-6;

struct LinearSystem {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
    double squaredResiduals = 0.0;
    size_t count = 0;
};

/// Adds the correspondences of source row @a v into @a sum (float within a row).
void accumulateRow(const PointLevel& source, const PointLevel& target, const Eigen::Matrix3f& R, const Eigen::Vector3f& t,
                   const IcpSettings& s, int v, PartialSum& sum)
{
    std::array<float, kSumSize> acc{};
    const Intrinsics& k = target.intrinsics;
    const float fx = float(k.fx), fy = float(k.fy), cx = float(k.cx), cy = float(k.cy);
    const float maxDistance2 = s.maxDistance * s.maxDistance;
    const cv::Vec3f* points = source.points.ptr<cv::Vec3f>(v);
    const cv::Vec3f* normals = source.normals.ptr<cv::Vec3f>(v);
    for (int u = 0; u < source.points.cols; ++u) {
        if (std::isnan(normals[u][0])) continue;
        const Eigen::Vector3f q = R * Eigen::Vector3f(points[u][0], points[u][1], points[u][2]) + t;
        if (q.z() <= 0.0f) continue;
        const int x = int(std::floor(fx * q.x() / q.z() + cx + 0.5f)), y = int(std::floor(fy * q.y() / q.z() + cy + 0.5f));
        if (x < 0 || y < 0 || x >= target.points.cols || y >= target.points.rows) continue;
        const cv::Vec3f& m = target.points.at<cv::Vec3f>(y, x);
        const cv::Vec3f& nm = target.normals.at<cv::Vec3f>(y, x);
        if (std::isnan(nm[0])) continue;
        const Eigen::Vector3f n(nm[0], nm[1], nm[2]);
        const Eigen::Vector3f d = q - Eigen::Vector3f(m[0], m[1], m[2]);
        if (d.squaredNorm() > maxDistance2) continue;
        const Eigen::Vector3f ns = R * Eigen::Vector3f(normals[u][0], normals[u][1], normals[u][2]);
        if (ns.dot(n) < s.minNormalCos) continue;
        const float r = n.dot(d);
        const float w = std::abs(r) <= s.huberDelta ? 1.0f : s.huberDelta / std::abs(r);
        const Eigen::Vector3f c = q.cross(n);
        const float J[6] = {c.x(), c.y(), c.z(), n.x(), n.y(), n.z()};
        int i = 0;
        for (int a = 0; a < 6; ++a)
            for (int b = a; b < 6; ++b) acc[i++] += w * J[a] * J[b];
        for (int a = 0; a < 6; ++a) acc[21 + a] += w * J[a] * r;
        acc[27] += r * r;
        acc[28] += 1.0f;
    }
    for (int i = 0; i < kSumSize; ++i) sum[i] = double(acc[i]);
}

LinearSystem buildSystem(const PointLevel& source, const PointLevel& target, const Eigen::Isometry3d& estimate,
                         const IcpSettings& s)
{
    const Eigen::Matrix3f R = estimate.linear().cast<float>();
    const Eigen::Vector3f t = estimate.translation().cast<float>();
    std::vector<PartialSum> rows(size_t(source.points.rows));
    tbb::parallel_for(tbb::blocked_range<int>(0, source.points.rows, 4), [&](const tbb::blocked_range<int>& range) {
        for (int v = range.begin(); v < range.end(); ++v) accumulateRow(source, target, R, t, s, v, rows[size_t(v)]);
    });
    PartialSum total{};
    for (const PartialSum& row : rows)
        for (int i = 0; i < kSumSize; ++i) total[i] += row[i];
    LinearSystem system;
    int i = 0;
    for (int a = 0; a < 6; ++a)
        for (int b = a; b < 6; ++b) system.JtJ(a, b) = system.JtJ(b, a) = total[i++];
    for (int a = 0; a < 6; ++a) system.Jtr[a] = total[21 + a];
    system.squaredResiduals = total[27];
    system.count = size_t(total[28]);
    return system;
}

/// The rigid motion of the twist (rotation vector, translation).
Eigen::Isometry3d twistToMotion(const Eigen::Matrix<double, 6, 1>& xi)
{
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d omega = xi.head<3>();
    const double angle = omega.norm();
    if (angle > 0.0) motion.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    motion.translation() = xi.tail<3>();
    return motion;
}

bool isWellConditioned(const Eigen::Matrix<double, 6, 6>& JtJ, double minRatio)
{
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(JtJ, Eigen::EigenvaluesOnly);
    const auto& values = eigen.eigenvalues(); // ascending
    return values[5] > 0.0 && values[0] > minRatio * values[5];
}

size_t countNormals(const PointLevel& level)
{
    size_t count = 0;
    for (int v = 0; v < level.normals.rows; ++v)
        for (int u = 0; u < level.normals.cols; ++u) count += !std::isnan(level.normals.at<cv::Vec3f>(v, u)[0]);
    return count;
}

} // namespace

IcpSolution alignPointToPlane(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& initial, const IcpSettings& settings)
{
    IcpSolution solution;
    solution.sourceToTarget = initial;
    const int levels = int(std::min({source.size(), target.size(), settings.iterations.size()}));
    for (int l = levels - 1; l >= 0; --l) {
        for (int it = 0; it < settings.iterations[size_t(l)]; ++it) {
            const LinearSystem system = buildSystem(source[size_t(l)], target[size_t(l)], solution.sourceToTarget, settings);
            if (l == 0) {
                solution.inliers = system.count;
                solution.rmse = system.count ? std::sqrt(system.squaredResiduals / double(system.count)) : 0.0;
            }
            if (system.count < 6 || !isWellConditioned(system.JtJ, settings.minEigenvalueRatio)) {
                solution.wellPosed = false;
                break;
            }
            const Eigen::Matrix<double, 6, 1> xi = system.JtJ.ldlt().solve(-system.Jtr);
            solution.sourceToTarget = twistToMotion(xi) * solution.sourceToTarget;
            ++solution.iterations;
            if (xi.head<3>().norm() < kConvergedStep && xi.tail<3>().norm() < kConvergedStep) break;
        }
    }
    solution.sourcePoints = countNormals(source[0]);
    return solution;
}

IcpSolution evaluateAlignment(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& pose, const IcpSettings& settings)
{
    IcpSolution solution;
    solution.sourceToTarget = pose;
    const LinearSystem system = buildSystem(source[0], target[0], pose, settings);
    solution.inliers = system.count;
    solution.rmse = system.count ? std::sqrt(system.squaredResiduals / double(system.count)) : 0.0;
    solution.sourcePoints = countNormals(source[0]);
    return solution;
}

} // namespace vdbpaint::internal
