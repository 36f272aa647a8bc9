#include "vdbpaint/render/SurfaceSplat.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace vdbpaint {

namespace {

/// The bits of a non-negative float, which order as the floats do.
uint32_t bitsOf(float value)
{
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

/// Orders by a non-negative value, then by point index.
uint64_t key(float value, size_t index) { return (uint64_t(bitsOf(value)) << 32) | uint64_t(index); }

template <typename Key>
void keepSmallest(std::atomic<Key>& slot, Key key)
{
    Key current = slot.load(std::memory_order_relaxed);
    while (key < current && !slot.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
    }
}

/// floor and ceil without a call into libm (x86-64's baseline has no rounding instruction).
int32_t floorToInt(float x)
{
    const int32_t i = int32_t(x);
    return i - int32_t(x < float(i));
}
int32_t ceilToInt(float x) { return -floorToInt(-x); }

/// The pixels whose centres lie within @a half of @a centre (pixels), at least the nearest one,
/// clipped to [0, @a size): [@a first, @a last], empty when @a first > @a last.
void footprint(float centre, float half, int size, int32_t& first, int32_t& last)
{
    const int32_t nearest = floorToInt(centre + 0.5f);
    first = std::max(0, std::min(nearest, ceilToInt(centre - half)));
    last = std::min(size - 1, std::max(nearest, floorToInt(centre + half)));
}

} // namespace

void SurfaceSplat::render(const std::vector<SurfacePoint>& points, const Intrinsics& camera, const Pose& cameraToWorld,
                          double voxelSize)
{
    mCamera = camera;
    project(points, cameraToWorld, voxelSize);
    const size_t pixels = size_t(camera.width) * size_t(camera.height);
    if (pixels != mPixels) {
        mNearest.reset(new std::atomic<uint32_t>[pixels]);
        mCentred.reset(new std::atomic<uint64_t>[pixels]);
        mPixels = pixels;
    }
    for (size_t i = 0; i < pixels; ++i) {
        mNearest[i].store(std::numeric_limits<uint32_t>::max(), std::memory_order_relaxed);
        mCentred[i].store(kEmpty, std::memory_order_relaxed);
    }
    forEachSplat([&](const Footprint& f, size_t, size_t pixel, float) { keepSmallest(mNearest[pixel], bitsOf(f.depth)); });
    const float sameSurface = float(kSameSurfaceVoxels * voxelSize);
    forEachSplat([&](const Footprint& f, size_t i, size_t pixel, float offset2) {
        float nearest;
        const uint32_t bits = mNearest[pixel].load(std::memory_order_relaxed);
        std::memcpy(&nearest, &bits, sizeof nearest);
        if (f.depth <= nearest + sameSurface) keepSmallest(mCentred[pixel], key(offset2, i));
    });
}

RenderedView SurfaceSplat::renderedView(const std::vector<SurfacePoint>& points) const
{
    const int w = mCamera.width, h = mCamera.height;
    RenderedView view;
    view.depth = cv::Mat::zeros(h, w, CV_32FC1);
    view.normal = cv::Mat::zeros(h, w, CV_8UC3);
    view.color = cv::Mat::zeros(h, w, CV_8UC3);
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            float* depth = view.depth.ptr<float>(v);
            cv::Vec3b* normal = view.normal.ptr<cv::Vec3b>(v);
            cv::Vec3b* colour = view.color.ptr<cv::Vec3b>(v);
            for (int u = 0; u < w; ++u) {
                const std::optional<size_t> i = pointAt(u, v);
                if (!i) continue;
                depth[u] = mInCamera[*i].z();
                const Eigen::Vector3f& n = points[*i].normal;
                const std::array<uint8_t, 3>& c = points[*i].colour;
                for (int k = 0; k < 3; ++k) {
                    normal[u][k] = static_cast<uint8_t>((n[k] + 1.0f) * 127.5f + 0.5f);
                    colour[u][k] = c[k];
                }
            }
        }
    });
    return view;
}

void SurfaceSplat::project(const std::vector<SurfacePoint>& points, const Pose& cameraToWorld, double voxelSize)
{
    const Eigen::Matrix3f toCamera = cameraToWorld.linear().transpose().cast<float>();
    const Eigen::Vector3f eye = cameraToWorld.translation().cast<float>();
    const Intrinsics& k = mCamera;
    mInCamera.resize(points.size());
    mNormals.resize(points.size());
    mFootprints.resize(points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const Eigen::Vector3f q = toCamera * (points[i].position - eye);
            mInCamera[i] = q;
            mNormals[i] = toCamera * points[i].normal;
            Footprint& f = mFootprints[i];
            f = {0.0f, 0.0f, q.z(), 0, -1, 0, -1};
            if (!(q.z() > 0.0f) || mNormals[i].dot(q) >= 0.0f) continue; // behind, or facing away
            const double u = k.fx * q.x() / q.z() + k.cx, v = k.fy * q.y() / q.z() + k.cy;
            const double half = 0.5 * voxelSize * k.fx / q.z(); // the voxel's half width, pixels
            if (!(std::abs(u - 0.5 * k.width) < 0.5 * k.width + half + 1.0 && std::abs(v - 0.5 * k.height) < 0.5 * k.height + half + 1.0))
                continue; // off the image (and keeps the casts to int in range)
            f.u = float(u);
            f.v = float(v);
            footprint(f.u, float(half), k.width, f.x0, f.x1);
            footprint(f.v, float(half), k.height, f.y0, f.y1);
        }
    });
}

template <typename SplatFunction>
void SurfaceSplat::forEachSplat(const SplatFunction& function) const
{
    const Intrinsics& k = mCamera;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mFootprints.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const Footprint& f = mFootprints[i];
            for (int32_t y = f.y0; y <= f.y1; ++y)
                for (int32_t x = f.x0; x <= f.x1; ++x)
                    function(f, i, size_t(y) * size_t(k.width) + size_t(x), (f.u - x) * (f.u - x) + (f.v - y) * (f.v - y));
        }
    });
}

} // namespace vdbpaint
