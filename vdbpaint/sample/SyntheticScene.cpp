#include "vdbpaint/sample/SyntheticScene.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/PoseFile.h"
#include "vdbpaint/io/ImageFile.h"
#include "vdbpaint/sample/SensorNoise.h"
#include "vdbpaint/sample/internal/RayCast.h"
#include "vdbpaint/sample/internal/SceneJson.h"
#include "vdbpaint/sample/internal/Shading.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <regex>
#include <sstream>

namespace vdbpaint::sample {

namespace {

using internal::albedo;
using internal::intersectPrimitive;
using internal::kTextureInset;
using internal::OrbitPath;
using internal::Primitive;
using internal::Ray;
using internal::reachesBox;
using internal::shading;

// ---------------------------------------------------------------------------------------------
// Writing. Every file goes through a temporary beside it and a rename, so an interrupted run
// never leaves a half-written frame for a reader to trip over.

std::filesystem::path frameFile(const std::filesystem::path& dir, int index, const char* suffix)
{
    return dir / fmt::format("frame-{:06d}.{}", index, suffix);
}

void writeTextFile(const std::filesystem::path& file, const std::string& text)
{
    writeFileAtomically(file, [&](std::ostream& out) { out << text; });
}

/// Metres to 16-bit millimetres; depths beyond the format's range become invalid.
cv::Mat depthToMillimetres(const cv::Mat& depth)
{
    cv::Mat mm(depth.size(), CV_16UC1);
    for (int v = 0; v < depth.rows; ++v)
        for (int u = 0; u < depth.cols; ++u) {
            const double value = std::round(double(depth.at<float>(v, u)) * 1000.0);
            mm.at<uint16_t>(v, u) = value > 0 && value <= 65535 ? uint16_t(value) : 0;
        }
    return mm;
}

/// Removes frame files of an earlier run, so a shorter run leaves no stale frames behind.
void removeOldFrames(const std::filesystem::path& dir)
{
    static const std::regex frameName(R"(frame-\d{6}\.(color\.png|depth\.png|pose\.txt|label\.png|instance\.png))");
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        if (!std::regex_match(entry.path().filename().string(), frameName)) continue;
        if (!std::filesystem::remove(entry.path(), ec) && ec)
            throw InputError(fmt::format("{}: cannot remove old frame: {}", entry.path().string(), ec.message()));
    }
    if (ec) throw InputError(fmt::format("{}: cannot list folder: {}", dir.string(), ec.message()));
}

} // namespace

// ---------------------------------------------------------------------------------------------

SyntheticScene SyntheticScene::fromJson(const std::string& text, const std::string& what)
{
    return SyntheticScene(internal::parseSceneJson(text, what));
}

SyntheticScene SyntheticScene::load(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(fmt::format("{}: cannot open scene file", file.string()));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw InputError(fmt::format("{}: cannot read scene file", file.string()));
    return fromJson(text.str(), file.string());
}

SyntheticScene SyntheticScene::builtin()
{
    return fromJson(builtinRoomJson(), "built-in room");
}

const ClassTable& SyntheticScene::classes() const
{
    return mData->classes;
}

std::optional<SyntheticScene::Hit> SyntheticScene::intersect(const Eigen::Vector3d& origin,
                                                             const Eigen::Vector3d& dir) const
{
    double nearest = std::numeric_limits<double>::infinity();
    const Primitive* hitPrimitive = nullptr;
    Eigen::Vector3d normal;
    const Ray ray(origin, dir);
    for (const internal::InstanceGroup& group : mData->groups) {
        if (group.end - group.begin > 1 && !reachesBox(group.bounds, ray, nearest)) continue;
        for (size_t i = group.begin; i < group.end; ++i) {
            const Primitive& p = mData->primitives[i];
            if (const auto hit = intersectPrimitive(p, ray, nearest)) {
                nearest = hit->distance;
                normal = hit->normal;
                hitPrimitive = &p;
            }
        }
    }
    if (!hitPrimitive) return std::nullopt;
    if (normal.dot(dir) > 0) normal = -normal;
    const Eigen::Vector3d point = origin + nearest * dir;
    const Eigen::Vector3f rgb = albedo(*hitPrimitive, point - kTextureInset * normal) * shading(normal);
    return Hit{nearest, point, normal, rgb, hitPrimitive->classId, hitPrimitive->instanceId};
}

RenderedFrame SyntheticScene::render(const Intrinsics& intrinsics, const Pose& cameraToWorld, bool noise,
                                     std::mt19937_64& rng) const
{
    if (!intrinsics.valid())
        throw InputError(fmt::format("render: invalid intrinsics ({}x{}, fx {}, fy {})", intrinsics.width,
                                     intrinsics.height, intrinsics.fx, intrinsics.fy));
    const cv::Size size(intrinsics.width, intrinsics.height);
    RenderedFrame frame;
    frame.cleanDepth = cv::Mat::zeros(size, CV_32FC1);
    frame.color = cv::Mat::zeros(size, CV_8UC3);
    frame.label = cv::Mat::zeros(size, CV_16UC1);
    frame.instance = cv::Mat::zeros(size, CV_16UC1);
    cv::Mat incidenceCos = cv::Mat::zeros(size, CV_32FC1);
    const Eigen::Matrix3d rotation = cameraToWorld.linear();
    const Eigen::Vector3d origin = cameraToWorld.translation();
    tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
            for (int u = 0; u < size.width; ++u) {
                // The camera-frame direction has z = 1, so the ray parameter is the z-depth.
                const Eigen::Vector3d dirCamera((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, 1.0);
                const Eigen::Vector3d dir = rotation * dirCamera;
                const auto hit = intersect(origin, dir);
                if (!hit) continue;
                frame.cleanDepth.at<float>(v, u) = float(hit->distance);
                const Eigen::Vector3f rgb = (hit->rgb * 255.0f).array().round().cwiseMax(0.0f).cwiseMin(255.0f);
                frame.color.at<cv::Vec3b>(v, u) = cv::Vec3b(uint8_t(rgb[0]), uint8_t(rgb[1]), uint8_t(rgb[2]));
                frame.label.at<uint16_t>(v, u) = uint16_t(hit->classId);
                frame.instance.at<uint16_t>(v, u) = uint16_t(hit->instanceId);
                incidenceCos.at<float>(v, u) = float(std::abs(dir.normalized().dot(hit->normal)));
            }
        }
    });
    frame.depth = frame.cleanDepth.clone();
    if (noise) applySensorNoise(frame.depth, frame.cleanDepth, incidenceCos, rng);
    return frame;
}

std::vector<Pose> SyntheticScene::cameraPath(int frames, const OrbitChange& change) const
{
    const OrbitPath& path = mData->path;
    const double radius = path.radius * change.radiusScale;
    const double height = path.height + change.heightOffset;
    const double phase = change.phaseDegrees * M_PI / 180.0;
    std::vector<Pose> poses;
    for (int i = 0; i < frames; ++i) {
        const double angle = 2.0 * M_PI * i / frames;
        const Eigen::Vector3d eye(path.center.x() + radius * std::cos(angle + phase),
                                  path.center.y() + radius * std::sin(angle + phase),
                                  height + path.heightVariation * std::sin(2.0 * angle));
        poses.push_back(lookAt(eye, path.target));
    }
    return poses;
}

Intrinsics sampleIntrinsics(int width, int height)
{
    const double f = width * 585.0 / 640.0;
    return Intrinsics{f, f, width / 2.0, height / 2.0, width, height};
}

namespace {

void checkOptions(const SampleOptions& opts)
{
    if (opts.frames < 1 || opts.frames > 1000000)
        throw InputError(fmt::format("sample: the frame count must be in 1..1000000, got {}", opts.frames));
    if (opts.width < 1 || opts.height < 1 || opts.width > 16384 || opts.height > 16384)
        throw InputError(fmt::format("sample: the image size must be in 1..16384 pixels, got {}x{}", opts.width, opts.height));
    const OrbitChange& o = opts.orbit;
    if (!(o.radiusScale > 0.0 && o.radiusScale <= 100.0) || !std::isfinite(o.heightOffset) || !std::isfinite(o.phaseDegrees))
        throw InputError(fmt::format("sample: the orbit change must be finite with a radius scale in (0, 100], got {}, {}, {}",
                                     o.radiusScale, o.heightOffset, o.phaseDegrees));
}

RenderedFrame renderFrame(const SyntheticScene& scene, const SampleOptions& opts, const Pose& pose, int index)
{
    // One generator per frame, seeded by (seed, frame): frames can render in any order.
    std::seed_seq seeds{uint32_t(opts.seed), uint32_t(opts.seed >> 32), uint32_t(index)};
    std::mt19937_64 rng(seeds);
    return scene.render(sampleIntrinsics(opts.width, opts.height), pose, opts.noise, rng);
}

} // namespace

RenderedFrame renderSampleFrame(const SyntheticScene& scene, const SampleOptions& opts, int index)
{
    checkOptions(opts);
    if (index < 0 || index >= opts.frames)
        throw InputError(fmt::format("sample: frame {} is outside 0..{}", index, opts.frames - 1));
    return renderFrame(scene, opts, scene.cameraPath(opts.frames, opts.orbit)[size_t(index)], index);
}

void writeSampleSequence(const SyntheticScene& scene, const std::filesystem::path& dir, const SampleOptions& opts,
                         const std::function<void(int framesDone)>& progress)
{
    checkOptions(opts);
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        throw InputError(fmt::format("{}: cannot create output folder{}", dir.string(), ec ? ": " + ec.message() : ""));
    removeOldFrames(dir);

    const Intrinsics intrinsics = sampleIntrinsics(opts.width, opts.height);
    writeTextFile(dir / "camera-intrinsics.txt",
                  fmt::format("{:.9g} 0 {:.9g}\n0 {:.9g} {:.9g}\n0 0 1\n", intrinsics.fx, intrinsics.cx, intrinsics.fy, intrinsics.cy));
    writeTextFile(dir / "classes.txt", scene.classes().toText());

    const std::vector<Pose> poses = scene.cameraPath(opts.frames, opts.orbit);
    std::mutex progressMutex;
    int framesDone = 0;
    tbb::parallel_for(0, opts.frames, [&](int i) {
        const RenderedFrame frame = renderFrame(scene, opts, poses[size_t(i)], i);
        cv::Mat bgr;
        cv::cvtColor(frame.color, bgr, cv::COLOR_RGB2BGR);
        writeImageFile(frameFile(dir, i, "color.png"), bgr);
        writeImageFile(frameFile(dir, i, "depth.png"), depthToMillimetres(frame.depth));
        writeImageFile(frameFile(dir, i, "label.png"), frame.label);
        writeImageFile(frameFile(dir, i, "instance.png"), frame.instance);
        writeTextFile(frameFile(dir, i, "pose.txt"), poseFileText(poses[size_t(i)]));
        if (progress) {
            const std::lock_guard<std::mutex> lock(progressMutex);
            progress(++framesDone);
        }
    });
}

} // namespace vdbpaint::sample
