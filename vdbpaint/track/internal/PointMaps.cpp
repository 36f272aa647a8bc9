#include "vdbpaint/track/internal/PointMaps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace vdbpaint::internal {

namespace {

/// Largest depth step between the neighbours of a normal, as a fraction of its depth, at full resolution.
constexpr float kNormalMaxJumpFraction = 0.05f;

bool isValid(const cv::Vec3f& p) { return !std::isnan(p[0]); }

template <typename RowFunction>
void forEachRow(int rows, const RowFunction& function)
{
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8), [&](const tbb::blocked_range<int>& range) {
        for (int v = range.begin(); v < range.end(); ++v) function(v);
    });
}

} // namespace

cv::Mat clipDepth(const cv::Mat& depth, float minDepth, float maxDepth)
{
    cv::Mat out(depth.size(), CV_32FC1);
    forEachRow(depth.rows, [&](int v) {
        const float* in = depth.ptr<float>(v);
        float* o = out.ptr<float>(v);
        for (int u = 0; u < depth.cols; ++u) o[u] = (in[u] >= minDepth && in[u] <= maxDepth) ? in[u] : 0.0f;
    });
    return out;
}

cv::Mat halveDepth(const cv::Mat& depth, float maxDifference)
{
    cv::Mat out = cv::Mat::zeros(depth.rows / 2, depth.cols / 2, CV_32FC1);
    forEachRow(out.rows, [&](int v) {
        const float* row0 = depth.ptr<float>(2 * v);
        const float* row1 = depth.ptr<float>(2 * v + 1);
        float* o = out.ptr<float>(v);
        for (int u = 0; u < out.cols; ++u) {
            const float d[4] = {row0[2 * u], row0[2 * u + 1], row1[2 * u], row1[2 * u + 1]};
            float nearest = std::numeric_limits<float>::max();
            for (float x : d)
                if (x > 0.0f && x < nearest) nearest = x;
            float sum = 0.0f;
            int count = 0;
            for (float x : d)
                if (x > 0.0f && x - nearest <= maxDifference) sum += x, ++count;
            o[u] = count ? sum / float(count) : 0.0f;
        }
    });
    return out;
}

Intrinsics halveIntrinsics(const Intrinsics& in)
{
    Intrinsics out = in;
    out.fx = in.fx / 2.0;
    out.fy = in.fy / 2.0;
    // Pixel (u, v) of the halved image covers pixels 2u and 2u + 1: its centre is at 2u + 0.5.
    out.cx = (in.cx - 0.5) / 2.0;
    out.cy = (in.cy - 0.5) / 2.0;
    out.width = in.width / 2;
    out.height = in.height / 2;
    return out;
}

cv::Mat backProject(const cv::Mat& depth, const Intrinsics& k)
{
    cv::Mat points(depth.size(), CV_32FC3);
    const float ifx = float(1.0 / k.fx), ify = float(1.0 / k.fy), cx = float(k.cx), cy = float(k.cy);
    forEachRow(depth.rows, [&](int v) {
        const float* d = depth.ptr<float>(v);
        cv::Vec3f* p = points.ptr<cv::Vec3f>(v);
        for (int u = 0; u < depth.cols; ++u) {
            const float z = d[u];
            p[u] = z > 0.0f ? cv::Vec3f((float(u) - cx) * ifx * z, (float(v) - cy) * ify * z, z) : cv::Vec3f(kNaN, kNaN, kNaN);
        }
    });
    return points;
}

namespace {

/// Whether pixel (@a u, @a v) and its four neighbours hold points, and the neighbours' depths
/// differ by at most @a maxJumpFraction times the pixel's depth along each axis.
bool hasSmoothNeighbourhood(const cv::Mat& points, int u, int v, float maxJumpFraction)
{
    if (u < 1 || v < 1 || u + 1 >= points.cols || v + 1 >= points.rows) return false;
    const cv::Vec3f &p = points.at<cv::Vec3f>(v, u), &l = points.at<cv::Vec3f>(v, u - 1), &r = points.at<cv::Vec3f>(v, u + 1),
                    &t = points.at<cv::Vec3f>(v - 1, u), &b = points.at<cv::Vec3f>(v + 1, u);
    if (!isValid(p) || !isValid(l) || !isValid(r) || !isValid(t) || !isValid(b)) return false;
    const float maxJump = maxJumpFraction * p[2];
    return std::abs(r[2] - l[2]) <= maxJump && std::abs(b[2] - t[2]) <= maxJump;
}

} // namespace

cv::Mat pointNormals(const cv::Mat& points, float maxJumpFraction)
{
    cv::Mat normals(points.size(), CV_32FC3, cv::Scalar(kNaN, kNaN, kNaN));
    forEachRow(points.rows, [&](int v) {
        for (int u = 1; u + 1 < points.cols; ++u) {
            if (!hasSmoothNeighbourhood(points, u, v, maxJumpFraction)) continue;
            // dy x dx faces the camera (x right, y down, z forward).
            const cv::Vec3f d = points.at<cv::Vec3f>(v + 1, u) - points.at<cv::Vec3f>(v - 1, u);
            cv::Vec3f c = d.cross(points.at<cv::Vec3f>(v, u + 1) - points.at<cv::Vec3f>(v, u - 1));
            const float len = float(cv::norm(c));
            if (len <= 0.0f) continue;
            c /= len;
            if (c.dot(points.at<cv::Vec3f>(v, u)) > 0.0f) c = -c;
            normals.at<cv::Vec3f>(v, u) = c;
        }
    });
    return normals;
}

float normalJumpFraction(int level) { return kNormalMaxJumpFraction * float(1 << level); }

std::vector<PointLevel> pointPyramid(const cv::Mat& depth, const Intrinsics& intrinsics, int levels)
{
    std::vector<PointLevel> pyramid;
    cv::Mat levelDepth = depth;
    Intrinsics levelIntrinsics = intrinsics;
    levelIntrinsics.width = depth.cols;
    levelIntrinsics.height = depth.rows;
    for (int l = 0; l < levels; ++l) {
        if (l > 0) {
            levelDepth = halveDepth(levelDepth, kHalvingMaxDifference);
            levelIntrinsics = halveIntrinsics(levelIntrinsics);
        }
        PointLevel level;
        level.intrinsics = levelIntrinsics;
        level.points = backProject(levelDepth, levelIntrinsics);
        level.normals = pointNormals(level.points, normalJumpFraction(l));
        pyramid.push_back(std::move(level));
    }
    return pyramid;
}

size_t validDepthCount(const cv::Mat& depth)
{
    size_t count = 0;
    for (int v = 0; v < depth.rows; ++v) {
        const float* d = depth.ptr<float>(v);
        for (int u = 0; u < depth.cols; ++u) count += d[u] > 0.0f && std::isfinite(d[u]);
    }
    return count;
}

} // namespace vdbpaint::internal
