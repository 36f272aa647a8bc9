#include "vdbpaint/render/SurfaceSplat.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace vdbpaint {

namespace {

constexpr uint64_t kEmpty = std::numeric_limits<uint64_t>::max();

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

void keepSmallest(std::atomic<uint64_t>& slot, uint64_t key)
{
    uint64_t current = slot.load(std::memory_order_relaxed);
    while (key < current && !slot.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
    }
}

struct PixelSpan {
    long first, last;
};

/// The pixels whose centres lie within @a half of @a centre (pixels), at least the nearest one,
/// clipped to [0, @a size).
PixelSpan footprint(double centre, double half, int size)
{
    const long nearest = long(std::floor(centre + 0.5));
    const long first = std::min(nearest, long(std::ceil(centre - half))), last = std::max(nearest, long(std::floor(centre + half)));
    return {std::max(0L, first), std::min(long(size) - 1, last)};
}

} // namespace

void SurfaceSplat::render(const std::vector<SurfacePoint>& points, const Intrinsics& camera, const Pose& cameraToWorld,
                          double voxelSize)
{
    mCamera = camera;
    mToWorld = cameraToWorld.linear();
    project(points, cameraToWorld);
    const size_t pixels = size_t(camera.width) * size_t(camera.height);
    if (pixels != mPixels) {
        mNearest.reset(new std::atomic<uint64_t>[pixels]);
        mCentred.reset(new std::atomic<uint64_t>[pixels]);
        mPixels = pixels;
    }
    for (size_t i = 0; i < pixels; ++i) {
        mNearest[i].store(kEmpty, std::memory_order_relaxed);
        mCentred[i].store(kEmpty, std::memory_order_relaxed);
    }
    forEachSplat(voxelSize, [&](size_t i, size_t pixel, float) { keepSmallest(mNearest[pixel], key(mInCamera[i].z(), i)); });
    const float sameSurface = float(kSameSurfaceVoxels * voxelSize);
    forEachSplat(voxelSize, [&](size_t i, size_t pixel, float offset2) {
        const float nearest = keyValue(mNearest[pixel].load(std::memory_order_relaxed));
        if (mInCamera[i].z() <= nearest + sameSurface) keepSmallest(mCentred[pixel], key(offset2, i));
    });
}

std::optional<size_t> SurfaceSplat::pointAt(int u, int v) const
{
    if (u < 0 || v < 0 || u >= mCamera.width || v >= mCamera.height) return std::nullopt;
    const uint64_t k = mCentred[size_t(v) * size_t(mCamera.width) + size_t(u)].load(std::memory_order_relaxed);
    if (k == kEmpty) return std::nullopt;
    return size_t(k & 0xffffffffu);
}

RenderedView SurfaceSplat::renderedView(const Scene& scene, const std::vector<SurfacePoint>& points) const
{
    const int w = mCamera.width, h = mCamera.height;
    RenderedView view;
    view.depth = cv::Mat::zeros(h, w, CV_32FC1);
    view.normal = cv::Mat::zeros(h, w, CV_8UC3);
    view.color = cv::Mat::zeros(h, w, CV_8UC3);
    const Eigen::Matrix3f toWorld = mToWorld.cast<float>();
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
        const openvdb::Vec3fGrid::ConstAccessor colour = scene.color->getConstAccessor();
        for (int v = rows.begin(); v < rows.end(); ++v)
            for (int u = 0; u < w; ++u) {
                const std::optional<size_t> i = pointAt(u, v);
                if (!i) continue;
                view.depth.at<float>(v, u) = mInCamera[*i].z();
                const Eigen::Vector3f n = toWorld * mNormals[*i];
                const openvdb::Vec3f c = colour.getValue(points[*i].voxel);
                for (int k = 0; k < 3; ++k) {
                    view.normal.at<cv::Vec3b>(v, u)[k] = static_cast<uint8_t>(std::lround((n[k] + 1.0f) * 127.5f));
                    view.color.at<cv::Vec3b>(v, u)[k] = static_cast<uint8_t>(std::clamp(c[k] * 255.0f + 0.5f, 0.0f, 255.0f));
                }
            }
    });
    return view;
}

void SurfaceSplat::project(const std::vector<SurfacePoint>& points, const Pose& cameraToWorld)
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
void SurfaceSplat::forEachSplat(double voxelSize, const SplatFunction& function) const
{
    const Intrinsics& k = mCamera;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mInCamera.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const Eigen::Vector3f& q = mInCamera[i];
            if (!(q.z() > 0.0f) || mNormals[i].dot(q) >= 0.0f) continue; // behind, or facing away
            const double u = k.fx * q.x() / q.z() + k.cx, v = k.fy * q.y() / q.z() + k.cy;
            const double half = 0.5 * voxelSize * k.fx / q.z(); // the voxel's half width, pixels
            const PixelSpan xs = footprint(u, half, k.width), ys = footprint(v, half, k.height);
            for (long y = ys.first; y <= ys.last; ++y)
                for (long x = xs.first; x <= xs.last; ++x)
                    function(i, size_t(y) * size_t(k.width) + size_t(x), float((u - x) * (u - x) + (v - y) * (v - y)));
        }
    });
}

} // namespace vdbpaint
