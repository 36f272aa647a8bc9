#include "vdbpaint/render/SurfaceView.h"

#include "vdbpaint/core/Palette.h"
#include "vdbpaint/render/RayCaster.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/SdfGradient.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace vdbpaint {

namespace {

/// The camera at 1 / scale resolution: pixel centres map to pixel centres.
Intrinsics scaled(const Intrinsics& k, int scale)
{
    Intrinsics low = k;
    const double s = 1.0 / scale;
    low.fx = k.fx * s;
    low.fy = k.fy * s;
    low.cx = (k.cx + 0.5) * s - 0.5;
    low.cy = (k.cy + 0.5) * s - 0.5;
    low.width = (k.width + scale - 1) / scale;
    low.height = (k.height + scale - 1) / scale;
    return low;
}

const cv::Vec3b kBackdrop(40, 40, 48);
constexpr uint8_t kUnlabelledGrey = 150;

/// A bright colour for segment @a id, from a hash of it: neighbouring ids look unrelated.
cv::Vec3b segmentColour(int32_t id)
{
    uint32_t h = static_cast<uint32_t>(id) * 2654435761u;
    h ^= h >> 15;
    h *= 2246822519u;
    h ^= h >> 13;
    return cv::Vec3b(uint8_t(60 + (h & 0xff) * 195 / 255), uint8_t(60 + ((h >> 8) & 0xff) * 195 / 255),
                     uint8_t(60 + ((h >> 16) & 0xff) * 195 / 255));
}

} // namespace

SurfaceView::SurfaceView(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld, int scale,
                         const RayCastOptions& options, bool link)
    : mCamera(camera), mLow(scaled(camera, std::max(1, scale))), mPose(cameraToWorld), mRange(options), mScale(std::max(1, scale))
{
    adopt(scene, rayCast(scene, mLow, mPose, nullptr, options), link);
}

SurfaceView::SurfaceView(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld,
                         const RenderedView& rendered, bool link)
    : mCamera(camera), mLow(camera), mPose(cameraToWorld), mScale(1)
{
    adopt(scene, rendered, link);
}

void SurfaceView::adopt(const Scene& scene, const RenderedView& r, bool link)
{
    mDepth = r.depth;
    mColour = r.color;
    mShade = cv::Mat::zeros(mLow.height, mLow.width, CV_8UC1);
    const Eigen::Matrix3f rot = mPose.linear().cast<float>();
    tbb::parallel_for(tbb::blocked_range<int>(0, mLow.height), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            const float* depth = mDepth.ptr<float>(v);
            const cv::Vec3b* normal = r.normal.ptr<cv::Vec3b>(v);
            uint8_t* shade = mShade.ptr<uint8_t>(v);
            const float y = float((v - mLow.cy) / mLow.fy);
            for (int u = 0; u < mLow.width; ++u) {
                if (depth[u] <= 0) continue;
                const cv::Vec3b n8 = normal[u];
                const Eigen::Vector3f n(n8[0] / 127.5f - 1.0f, n8[1] / 127.5f - 1.0f, n8[2] / 127.5f - 1.0f);
                const Eigen::Vector3f ray = rot * Eigen::Vector3f(float((u - mLow.cx) / mLow.fx), y, 1.0f);
                // A headlight: surfaces facing the camera are bright, grazing ones darker.
                const float lambert = std::abs(n.dot(ray)) / std::sqrt(n.squaredNorm() * ray.squaredNorm());
                shade[u] = static_cast<uint8_t>(255.0f * (0.3f + 0.7f * std::min(lambert, 1.0f)) + 0.5f);
            }
        }
    });
    mSurfacePixels = static_cast<size_t>(cv::countNonZero(mDepth));
    if (link) relink(scene);
    else mQ.assign(size_t(mLow.width) * size_t(mLow.height), nullptr);
}

void SurfaceView::relink(const Scene& scene)
{
    const size_t pixels = size_t(mLow.width) * size_t(mLow.height);
    mQ.assign(pixels, nullptr);
    mSegment.assign(scene.segment ? pixels : 0, 0);
    mSource.assign(scene.labelSource ? pixels : 0, 0);
    if (!scene.labelQ && !scene.segment && !scene.labelSource) return;
    // The camera in index space (the transform is uniform and axis-aligned: VolumeCheck.h).
    const openvdb::Vec3d o = scene.indexOrigin();
    const double toIndex = 1.0 / scene.voxelSize();
    const Eigen::Matrix3d rotation = mPose.linear() * toIndex;
    const Eigen::Vector3d eye = (mPose.translation() - Eigen::Vector3d(o.x(), o.y(), o.z())) * toIndex;
    tbb::parallel_for(tbb::blocked_range<int>(0, mLow.height), [&](const tbb::blocked_range<int>& rows) {
        std::optional<openvdb::Int64Grid::ConstAccessor> q;
        std::optional<openvdb::Int32Grid::ConstAccessor> segment, source;
        if (scene.labelQ) q.emplace(scene.labelQ->getConstAccessor());
        if (scene.segment) segment.emplace(scene.segment->getConstAccessor());
        if (scene.labelSource) source.emplace(scene.labelSource->getConstAccessor());
        for (int v = rows.begin(); v < rows.end(); ++v) {
            const float* depth = mDepth.ptr<float>(v);
            for (int u = 0; u < mLow.width; ++u) {
                const double d = depth[u];
                if (d <= 0) continue;
                const Eigen::Vector3d p = eye + rotation * Eigen::Vector3d((u - mLow.cx) / mLow.fx * d, (v - mLow.cy) / mLow.fy * d, d);
                const openvdb::Coord ijk = openvdb::Coord::round(openvdb::Vec3d(p.x(), p.y(), p.z()));
                const size_t pixel = size_t(v) * size_t(mLow.width) + size_t(u);
                if (segment) mSegment[pixel] = std::max(0, segment->getValue(ijk));
                if (source) mSource[pixel] = uint8_t(std::clamp(source->getValue(ijk), 0, kLabelSourceCount - 1));
                const openvdb::Int64Tree::LeafNodeType* leaf = q ? q->probeConstLeaf(ijk) : nullptr;
                if (!leaf) continue;
                const openvdb::Index i = leaf->coordToOffset(ijk);
                if (leaf->isValueOn(i)) mQ[pixel] = leaf->buffer().data() + i;
            }
        }
    });
}

cv::Mat SurfaceView::compose(const Scene& scene, DisplayMode mode, const std::bitset<256>& hidden) const
{
    std::array<cv::Vec3b, 256> palette;
    for (int id = 0; id < 256; ++id) {
        const ClassInfo* info = scene.classes.find(id);
        const std::array<uint8_t, 3> c = info ? info->color : defaultClassColor(id);
        palette[id] = cv::Vec3b(c[0], c[1], c[2]);
    }
    std::array<cv::Vec3b, kLabelSourceCount> sourceColours;
    for (int s = 0; s < kLabelSourceCount; ++s) {
        const std::array<uint8_t, 3> c = labelSourceColour(static_cast<LabelSource>(s));
        sourceColours[size_t(s)] = cv::Vec3b(c[0], c[1], c[2]);
    }
    const cv::Vec3b grey(kUnlabelledGrey, kUnlabelledGrey, kUnlabelledGrey);
    const auto shaded = [](const cv::Vec3b& c, int s) {
        return cv::Vec3b(uint8_t(c[0] * s / 255), uint8_t(c[1] * s / 255), uint8_t(c[2] * s / 255));
    };
    cv::Mat out(mCamera.height, mCamera.width, CV_8UC3);
    tbb::parallel_for(tbb::blocked_range<int>(0, mCamera.height, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            const int lv = v / mScale;
            const size_t rowStart = size_t(lv) * size_t(mLow.width);
            cv::Vec3b* row = out.ptr<cv::Vec3b>(v);
            const float* depth = mDepth.ptr<float>(lv);
            const cv::Vec3b* colour = mColour.ptr<cv::Vec3b>(lv);
            const uint8_t* shade = mShade.ptr<uint8_t>(lv);
            const int64_t* const* q = mQ.data() + rowStart;
            const int32_t* segment = mSegment.empty() ? nullptr : mSegment.data() + rowStart;
            const uint8_t* source = mSource.empty() ? nullptr : mSource.data() + rowStart;
            for (int u = 0; u < mCamera.width; ++u) {
                const int lu = u / mScale;
                const int s = shade[lu];
                if (depth[lu] <= 0) row[u] = kBackdrop;
                else if (mode == DisplayMode::Segments) {
                    const int32_t sid = segment ? segment[lu] : 0;
                    row[u] = shaded(sid > 0 ? segmentColour(sid) : grey, s);
                }
                else if (mode == DisplayMode::Provenance) row[u] = shaded(sourceColours[source ? source[lu] : 0], s);
                else {
                    int id = 0;
                    if (mode != DisplayMode::Colour && q[lu]) id = std::max(0, ClassDistribution::unpack(*q[lu]).top());
                    const bool labelled = id > 0 && !hidden[size_t(id)];
                    if (mode == DisplayMode::Labels) row[u] = shaded(labelled ? palette[size_t(id)] : grey, s);
                    else if (mode == DisplayMode::Blend && labelled) {
                        const cv::Vec3b c = shaded(palette[size_t(id)], s), f = colour[lu];
                        row[u] = cv::Vec3b(uint8_t((f[0] + c[0]) / 2), uint8_t((f[1] + c[1]) / 2), uint8_t((f[2] + c[2]) / 2));
                    }
                    else row[u] = colour[lu];
                }
            }
        }
    });
    return out;
}

std::optional<Eigen::Vector3d> SurfaceView::pick(double u, double v) const
{
    const int lu = static_cast<int>(std::floor((u + 0.5) / mScale)), lv = static_cast<int>(std::floor((v + 0.5) / mScale));
    if (lu < 0 || lv < 0 || lu >= mLow.width || lv >= mLow.height) return std::nullopt;
    const float d = mDepth.at<float>(lv, lu);
    if (d <= 0) return std::nullopt;
    return mPose * Eigen::Vector3d((lu - mLow.cx) / mLow.fx * d, (lv - mLow.cy) / mLow.fy * d, d);
}

bool SurfaceView::sees(const Scene& scene, const openvdb::Coord& ijk, double tolerance) const
{
    const openvdb::Vec3d w = scene.transform()->indexToWorld(ijk);
    const Eigen::Vector3d world(w.x(), w.y(), w.z());
    const Eigen::Vector3d c = mPose.inverse() * world;
    if (c.z() <= 0) return false;
    const int u = static_cast<int>(std::lround(mLow.fx * c.x() / c.z() + mLow.cx));
    const int v = static_cast<int>(std::lround(mLow.fy * c.y() / c.z() + mLow.cy));
    if (u < 0 || v < 0 || u >= mLow.width || v >= mLow.height) return false;
    const float d = mDepth.at<float>(v, u);
    if (d <= 0 || std::abs(c.z() - d) > tolerance) return false;
    const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
    const openvdb::Vec3f g = sdfGradient(acc, ijk);
    // The sdf grows towards the camera on a surface that faces it.
    return Eigen::Vector3d(g.x(), g.y(), g.z()).dot(mPose.translation() - world) > 0;
}

std::function<bool(const openvdb::Coord&)> SurfaceView::visibleVoxels(const Scene& scene) const
{
    const double tolerance = kBrushDepthToleranceVoxels * scene.voxelSize();
    return [this, &scene, tolerance](const openvdb::Coord& ijk) { return sees(scene, ijk, tolerance); };
}

} // namespace vdbpaint
