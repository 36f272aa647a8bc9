#include "vdbpaint/track/internal/ModelMaps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>

namespace vdbpaint::internal {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr uint64_t kEmpty = std::numeric_limits<uint64_t>::max();

/// Points within this many voxels behind a pixel's nearest belong to its surface.
constexpr double kSameSurfaceVoxels = 2.0;

/// Orders by a non-negative value (such floats order as their bits), then by point index.
uint64_t key(float value, size_t index)
{
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return (uint64_t(bits) << 32) | uint64_t(index);
}

float keyValue(uint64_t key)
{
    const uint32_t bits = uint32_t(key >> 32);
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

struct PixelSpan {
    long first, last;
};

/// The pixels whose centres lie within @a half of @a centre (pixels), at least the nearest one,
/// clipped to [0, @a size): a wider splat would spill a near surface over the one behind it.
PixelSpan footprint(double centre, double half, int size)
{
    const long nearest = long(std::floor(centre + 0.5));
    const long first = std::min(nearest, long(std::ceil(centre - half))), last = std::max(nearest, long(std::floor(centre + half)));
    return {std::max(0L, first), std::min(long(size) - 1, last)};
}

void keepSmallest(std::atomic<uint64_t>& slot, uint64_t key)
{
    uint64_t current = slot.load(std::memory_order_relaxed);
    while (key < current && !slot.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
    }
}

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
    project(points, cameraToWorld);
    mPyramid.resize(size_t(levels));
    fillKeys(camera, voxelSize);
    mPyramid[0].intrinsics = camera;
    resolve(mPyramid[0]);
    for (size_t l = 1; l < mPyramid.size(); ++l) halveLevel(mPyramid[l - 1], mPyramid[l]);
    // Only at full resolution: at the coarse levels a depth step between neighbours is most of
    // the view (the room's sample at 40x30 then kept too few normals to track).
    dropDepthEdges(mPyramid[0], normalJumpFraction(0));
    return mPyramid;
}

void ModelSplatter::project(const std::vector<SurfacePoint>& points, const Pose& cameraToWorld)
{
    const Eigen::Matrix3f toCamera = cameraToWorld.linear().transpose().cast<float>();
    const Eigen::Vector3f eye = cameraToWorld.translation().cast<float>();
    mInCamera.resize(points.size());
    mNormals.resize(points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            mInCamera[i] = toCamera * (points[i].position - eye);
            mNormals[i] = toCamera * points[i].normal;
        }
    });
}

template <typename SplatFunction>
void ModelSplatter::forEachSplat(const Intrinsics& k, double voxelSize, const SplatFunction& function) const
{
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mInCamera.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const Eigen::Vector3f& q = mInCamera[i];
            if (!(q.z() > 0.0f)) continue;
            const double u = k.fx * q.x() / q.z() + k.cx, v = k.fy * q.y() / q.z() + k.cy;
            const double half = 0.5 * voxelSize * k.fx / q.z(); // the voxel's half width, pixels
            const PixelSpan xs = footprint(u, half, k.width), ys = footprint(v, half, k.height);
            for (long y = ys.first; y <= ys.last; ++y)
                for (long x = xs.first; x <= xs.last; ++x)
                    function(i, size_t(y) * size_t(k.width) + size_t(x), float((u - x) * (u - x) + (v - y) * (v - y)));
        }
    });
}

void ModelSplatter::fillKeys(const Intrinsics& k, double voxelSize)
{
    const size_t pixels = size_t(k.width) * size_t(k.height);
    if (pixels != mKeyCount) {
        mNearest.reset(new std::atomic<uint64_t>[pixels]);
        mCentred.reset(new std::atomic<uint64_t>[pixels]);
        mKeyCount = pixels;
    }
    for (size_t i = 0; i < pixels; ++i) {
        mNearest[i].store(kEmpty, std::memory_order_relaxed);
        mCentred[i].store(kEmpty, std::memory_order_relaxed);
    }
    forEachSplat(k, voxelSize, [&](size_t i, size_t pixel, float) { keepSmallest(mNearest[pixel], key(mInCamera[i].z(), i)); });
    const float sameSurface = float(kSameSurfaceVoxels * voxelSize);
    forEachSplat(k, voxelSize, [&](size_t i, size_t pixel, float offset2) {
        const float nearest = keyValue(mNearest[pixel].load(std::memory_order_relaxed));
        if (mInCamera[i].z() <= nearest + sameSurface) keepSmallest(mCentred[pixel], key(offset2, i));
    });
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
                const uint64_t key = mCentred[size_t(v) * size_t(k.width) + size_t(u)].load(std::memory_order_relaxed);
                if (key == kEmpty) {
                    p[u] = n[u] = cv::Vec3f(kNaN, kNaN, kNaN);
                    continue;
                }
                const size_t i = size_t(key & 0xffffffffu);
                p[u] = cv::Vec3f(mInCamera[i].x(), mInCamera[i].y(), mInCamera[i].z());
                n[u] = cv::Vec3f(mNormals[i].x(), mNormals[i].y(), mNormals[i].z());
            }
        }
    });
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
