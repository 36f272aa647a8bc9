#include "vdbpaint/track/internal/ModelMaps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace vdbpaint::internal {

namespace {

/// Half the resolution: each pixel keeps the nearest point of its 2x2 block (a point, not an
/// average, so it stays on the surface).
void halveLevel(const PointLevel& fine, PointLevel& coarse)
{
    coarse.intrinsics = halveIntrinsics(fine.intrinsics);
    const cv::Size size(coarse.intrinsics.width, coarse.intrinsics.height);
    coarse.points.create(size, CV_32FC3);
    coarse.normals.create(size, CV_32FC3);
    coarse.points.setTo(cv::Scalar(kNaN, kNaN, kNaN));
    coarse.normals.setTo(cv::Scalar(kNaN, kNaN, kNaN));
    tbb::parallel_for(tbb::blocked_range<int>(0, size.height, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
            for (int u = 0; u < size.width; ++u) {
                float nearest = std::numeric_limits<float>::max();
                for (int k = 0; k < 4; ++k) {
                    const int y = 2 * v + k / 2, x = 2 * u + k % 2;
                    const cv::Vec3f& p = fine.points.at<cv::Vec3f>(y, x);
                    if (std::isnan(p[0]) || !(p[2] < nearest)) continue;
                    nearest = p[2];
                    coarse.points.at<cv::Vec3f>(v, u) = p;
                    coarse.normals.at<cv::Vec3f>(v, u) = fine.normals.at<cv::Vec3f>(y, x);
                }
            }
    });
}

/// Whether a neighbour of pixel (@a u, @a v) holds a point whose depth differs by more than half
/// the normals' jump limit (PointMaps.h): the pixel lies on a depth edge. Missing neighbours
/// (the splats' gaps) do not make an edge.
bool atDepthEdge(const cv::Mat& points, int u, int v, float maxJumpFraction)
{
    const cv::Vec3f& p = points.at<cv::Vec3f>(v, u);
    if (std::isnan(p[0])) return false;
    const float maxJump = maxJumpFraction * p[2];
    const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
    for (int i = 0; i < 4; ++i) {
        const int x = u + du[i], y = v + dv[i];
        if (x < 0 || y < 0 || x >= points.cols || y >= points.rows) continue;
        const cv::Vec3f& q = points.at<cv::Vec3f>(y, x);
        if (!std::isnan(q[0]) && std::abs(q[2] - p[2]) > 0.5f * maxJump) return true;
    }
    return false;
}

/// Leaves the pixels on depth edges without a normal, as the frame's own pyramid has none there
/// either: a correspondence across a depth edge is unreliable.
void dropDepthEdges(PointLevel& level, float maxJumpFraction)
{
    tbb::parallel_for(tbb::blocked_range<int>(0, level.points.rows, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
            for (int u = 0; u < level.points.cols; ++u)
                if (atDepthEdge(level.points, u, v, maxJumpFraction))
                    level.normals.at<cv::Vec3f>(v, u) = cv::Vec3f(kNaN, kNaN, kNaN);
    });
}

} // namespace

const std::vector<PointLevel>& ModelSplatter::splat(const std::vector<SurfacePoint>& points, const Intrinsics& camera,
                                                   const Pose& cameraToWorld, double voxelSize, int levels)
{
    mSplat.render(points, camera, cameraToWorld, voxelSize);
    mPyramid.resize(size_t(levels));
    mPyramid[0].intrinsics = camera;
    resolve(mPyramid[0]);
    for (size_t l = 1; l < mPyramid.size(); ++l) halveLevel(mPyramid[l - 1], mPyramid[l]);
    // Only at full resolution: at the coarse levels a depth step between neighbours is most of
    // the view (the room's sample at 40x30 then kept too few normals to track).
    dropDepthEdges(mPyramid[0], normalJumpFraction(0));
    return mPyramid;
}

void ModelSplatter::resolve(PointLevel& level) const
{
    const Intrinsics& k = level.intrinsics;
    level.points.create(k.height, k.width, CV_32FC3);
    level.normals.create(k.height, k.width, CV_32FC3);
    tbb::parallel_for(tbb::blocked_range<int>(0, k.height, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            cv::Vec3f* p = level.points.ptr<cv::Vec3f>(v);
            cv::Vec3f* n = level.normals.ptr<cv::Vec3f>(v);
            for (int u = 0; u < k.width; ++u) {
                const std::optional<size_t> i = mSplat.pointAt(u, v);
                if (!i) {
                    p[u] = n[u] = cv::Vec3f(kNaN, kNaN, kNaN);
                    continue;
                }
                const Eigen::Vector3f& q = mSplat.inCamera()[*i];
                const Eigen::Vector3f& m = mSplat.normalsInCamera()[*i];
                p[u] = cv::Vec3f(q.x(), q.y(), q.z());
                n[u] = cv::Vec3f(m.x(), m.y(), m.z());
            }
        }
    });
}

cv::Mat ModelSplatter::intensity(const std::vector<SurfacePoint>& points) const
{
    const Intrinsics& k = mPyramid[0].intrinsics;
    cv::Mat image(k.height, k.width, CV_32FC1);
    tbb::parallel_for(tbb::blocked_range<int>(0, k.height, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            float* row = image.ptr<float>(v);
            for (int u = 0; u < k.width; ++u) {
                const std::optional<size_t> i = mSplat.pointAt(u, v);
                const auto& c = i ? points[*i].colour : std::array<uint8_t, 3>{};
                // Rec. 601 luma, as cv::cvtColor's RGB2GRAY.
                row[u] = i ? (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) / 255.0f : kNaN;
            }
        }
    });
    return image;
}

cv::Mat levelDepth(const PointLevel& level)
{
    cv::Mat depth = cv::Mat::zeros(level.points.size(), CV_32FC1);
    for (int v = 0; v < depth.rows; ++v)
        for (int u = 0; u < depth.cols; ++u) {
            const float z = level.points.at<cv::Vec3f>(v, u)[2];
            if (!std::isnan(z)) depth.at<float>(v, u) = z;
        }
    return depth;
}

} // namespace vdbpaint::internal
