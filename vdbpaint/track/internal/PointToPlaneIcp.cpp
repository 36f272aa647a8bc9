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

using RowSum = std::array<float, kSumSize>;

/// One pyramid level's inputs; the intensities are null without a photometric term.
struct LevelInputs {
    const PointLevel& source;
    const PointLevel& target;
    const IntensityLevel* sourceIntensity = nullptr;
    const IntensityLevel* referenceIntensity = nullptr;
};

/// Adds w J^T J and w J^T r of a residual r whose gradient with respect to the moved point @a q
/// is @a direction (J = [q x direction, direction]: the left-multiplied twist's derivative).
inline void addResidual(const Eigen::Vector3f& q, const Eigen::Vector3f& direction, float r, float w, RowSum& acc)
{
    const Eigen::Vector3f c = q.cross(direction);
    const float J[6] = {c.x(), c.y(), c.z(), direction.x(), direction.y(), direction.z()};
    int i = 0;
    for (int a = 0; a < 6; ++a)
        for (int b = a; b < 6; ++b) acc[i++] += w * J[a] * J[b];
    for (int a = 0; a < 6; ++a) acc[21 + a] += w * J[a] * r;
}

/// The point-to-plane residual of the moved point @a q with normal @a ns (moved too), if the
/// target pixel it projects to holds a correspondence.
void addGeometric(const PointLevel& target, const Eigen::Vector3f& q, const Eigen::Vector3f& ns, const IcpSettings& s,
                  RowSum& acc)
{
    const Intrinsics& k = target.intrinsics;
    const float fx = float(k.fx), fy = float(k.fy), cx = float(k.cx), cy = float(k.cy);
    const int x = int(std::floor(fx * q.x() / q.z() + cx + 0.5f)), y = int(std::floor(fy * q.y() / q.z() + cy + 0.5f));
    if (x < 0 || y < 0 || x >= target.points.cols || y >= target.points.rows) return;
    const cv::Vec3f& m = target.points.at<cv::Vec3f>(y, x);
    const cv::Vec3f& nm = target.normals.at<cv::Vec3f>(y, x);
    if (std::isnan(nm[0])) return;
    const Eigen::Vector3f n(nm[0], nm[1], nm[2]);
    const Eigen::Vector3f d = q - Eigen::Vector3f(m[0], m[1], m[2]);
    if (d.squaredNorm() > s.maxDistance * s.maxDistance) return;
    if (ns.dot(n) < s.minNormalCos) return;
    const float r = n.dot(d);
    const float w = std::abs(r) <= s.huberDelta ? 1.0f : s.huberDelta / std::abs(r);
    addResidual(q, n, r, w, acc);
    acc[27] += r * r;
    acc[28] += 1.0f;
}

float bilinear(const cv::Mat& image, int x0, int y0, float ax, float ay)
{
    const float* r0 = image.ptr<float>(y0);
    const float* r1 = image.ptr<float>(y0 + 1);
    return (1.0f - ay) * ((1.0f - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1.0f - ax) * r1[x0] + ax * r1[x0 + 1]);
}

/// The photometric residual of the moved point @a q, whose frame intensity is @a intensity: the
/// reference's intensity where it projects (bilinear) minus it, where the target's depth shows
/// the point unoccluded.
void addPhotometric(const LevelInputs& in, const Eigen::Vector3f& q, float intensity, const IcpSettings& s, RowSum& acc)
{
    const Intrinsics& k = in.target.intrinsics;
    const float fx = float(k.fx), fy = float(k.fy);
    const float x = fx * q.x() / q.z() + float(k.cx), y = fy * q.y() / q.z() + float(k.cy);
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const IntensityLevel& reference = *in.referenceIntensity;
    // Inside the border, where the gradients are defined.
    if (x0 < 1 || y0 < 1 || x0 + 2 >= reference.intensity.cols || y0 + 2 >= reference.intensity.rows) return;
    const cv::Vec3f& m = in.target.points.at<cv::Vec3f>(int(std::floor(y + 0.5f)), int(std::floor(x + 0.5f)));
    if (std::isnan(m[0]) || std::abs(m[2] - q.z()) > s.maxOcclusionDepth) return;
    const float ax = x - float(x0), ay = y - float(y0);
    const float r = bilinear(reference.intensity, x0, y0, ax, ay) - intensity;
    const float gx = fx * bilinear(reference.gradX, x0, y0, ax, ay), gy = fy * bilinear(reference.gradY, x0, y0, ax, ay);
    if (std::isnan(r) || std::isnan(gx) || std::isnan(gy)) return; // a model view's hole
    const float iz = 1.0f / q.z();
    const Eigen::Vector3f direction(gx * iz, gy * iz, -(gx * q.x() + gy * q.y()) * iz * iz);
    const float delta = s.intensityHuberDelta;
    const float w = s.photometricWeight * (std::abs(r) <= delta ? 1.0f : delta / std::abs(r));
    addResidual(q, direction, r, w, acc);
}

/// Adds the residuals of source row @a v into @a sum (float within a row).
void accumulateRow(const LevelInputs& in, const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const IcpSettings& s, int v,
                   PartialSum& sum)
{
    RowSum acc{};
    const cv::Vec3f* points = in.source.points.ptr<cv::Vec3f>(v);
    const cv::Vec3f* normals = in.source.normals.ptr<cv::Vec3f>(v);
    const float* intensities = in.sourceIntensity ? in.sourceIntensity->intensity.ptr<float>(v) : nullptr;
    for (int u = 0; u < in.source.points.cols; ++u) {
        if (std::isnan(points[u][0]) || (!intensities && std::isnan(normals[u][0]))) continue;
        const Eigen::Vector3f q = R * Eigen::Vector3f(points[u][0], points[u][1], points[u][2]) + t;
        if (q.z() <= 0.0f) continue;
        if (!std::isnan(normals[u][0]))
            addGeometric(in.target, q, R * Eigen::Vector3f(normals[u][0], normals[u][1], normals[u][2]), s, acc);
        if (intensities) addPhotometric(in, q, intensities[u], s, acc);
    }
    for (int i = 0; i < kSumSize; ++i) sum[i] = double(acc[i]);
}

LinearSystem buildSystem(const LevelInputs& in, const Eigen::Isometry3d& estimate, const IcpSettings& s)
{
    const Eigen::Matrix3f R = estimate.linear().cast<float>();
    const Eigen::Vector3f t = estimate.translation().cast<float>();
    std::vector<PartialSum> rows(size_t(in.source.points.rows));
    tbb::parallel_for(tbb::blocked_range<int>(0, in.source.points.rows, 4), [&](const tbb::blocked_range<int>& range) {
        for (int v = range.begin(); v < range.end(); ++v) accumulateRow(in, R, t, s, v, rows[size_t(v)]);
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

/// Level @a l's inputs: with intensities where they are given, weighted and of the level's size.
LevelInputs levelInputs(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target, size_t l,
                        const IcpSettings& settings, const IntensityPair* intensities)
{
    LevelInputs in{source[l], target[l]};
    if (!intensities || settings.photometricWeight <= 0.0f) return in;
    if (l >= intensities->source.size() || l >= intensities->reference.size()) return in;
    const cv::Size size = source[l].points.size();
    if (intensities->source[l].intensity.size() != size || intensities->reference[l].intensity.size() != target[l].points.size())
        return in;
    in.sourceIntensity = &intensities->source[l];
    in.referenceIntensity = &intensities->reference[l];
    return in;
}

} // namespace

IcpSolution alignPointToPlane(const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                              const Eigen::Isometry3d& initial, const IcpSettings& settings, const IntensityPair* intensities)
{
    IcpSolution solution;
    solution.sourceToTarget = initial;
    const int levels = int(std::min({source.size(), target.size(), settings.iterations.size()}));
    for (int l = levels - 1; l >= 0; --l) {
        const LevelInputs in = levelInputs(source, target, size_t(l), settings, intensities);
        for (int it = 0; it < settings.iterations[size_t(l)]; ++it) {
            const LinearSystem system = buildSystem(in, solution.sourceToTarget, settings);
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
    const LinearSystem system = buildSystem(LevelInputs{source[0], target[0]}, pose, settings);
    solution.inliers = system.count;
    solution.rmse = system.count ? std::sqrt(system.squaredResiduals / double(system.count)) : 0.0;
    solution.sourcePoints = countNormals(source[0]);
    return solution;
}

} // namespace vdbpaint::internal
