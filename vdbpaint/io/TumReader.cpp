/// @file TumReader.cpp
/// @brief The "tum" layout (TUM RGB-D benchmark): rgb.txt, depth.txt, groundtruth.txt, associated
/// by timestamp.

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"
#include "vdbpaint/io/internal/Readers.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

namespace vdbpaint::internal {

namespace {

constexpr double kTumDepthScale = 5000.0;      // TUM depth PNGs: value / 5000 = metres
constexpr double kTumMaxTimeDifference = 0.02; // seconds, as TUM's associate.py uses
constexpr double kQuaternionNormTolerance = 1e-2; // groundtruth.txt prints 4 decimals; allow that rounding

/// One data line of a TUM list file: the timestamp (seconds) and the remaining fields.
struct TimedLine {
    double time = 0.0;
    std::vector<std::string> fields;
    int lineNumber = 0;
};

bool parseNumber(const std::string& text, double& value)
{
    char* end = nullptr;
    value = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0';
}

/// The data lines of @a file ('#' starts a comment line), sorted by timestamp, each with at least
/// @a fieldCount fields after the timestamp.
/// @throw InputError naming the file and line when it is unreadable or a line is malformed.
std::vector<TimedLine> readTimedLines(const fs::path& file, size_t fieldCount)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open (the TUM layout needs rgb.txt and depth.txt, and groundtruth.txt for poses)",
                                          file.string()));
    skipByteOrderMark(in);
    std::vector<TimedLine> lines;
    int lineNumber = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNumber;
        std::istringstream tokens(line);
        std::string first;
        if (!(tokens >> first) || first[0] == '#') continue;
        TimedLine timed;
        timed.lineNumber = lineNumber;
        if (!parseNumber(first, timed.time) || !std::isfinite(timed.time))
            throw InputError(fmt::format("{}:{}: '{}' is not a timestamp", file.string(), lineNumber, first));
        for (std::string t; tokens >> t;) timed.fields.push_back(t);
        if (timed.fields.size() < fieldCount)
            throw InputError(fmt::format("{}:{}: expected a timestamp and {} more fields, found {}", file.string(),
                                         lineNumber, fieldCount, timed.fields.size()));
        lines.push_back(std::move(timed));
    }
    std::stable_sort(lines.begin(), lines.end(), [](const TimedLine& a, const TimedLine& b) { return a.time < b.time; });
    return lines;
}

/// The line of @a sorted nearest in time to @a time, if within kTumMaxTimeDifference.
const TimedLine* nearest(const std::vector<TimedLine>& sorted, double time)
{
    const auto after = std::lower_bound(sorted.begin(), sorted.end(), time,
                                        [](const TimedLine& l, double t) { return l.time < t; });
    const TimedLine* best = nullptr;
    if (after != sorted.end()) best = &*after;
    if (after != sorted.begin() && (!best || time - std::prev(after)->time < best->time - time)) best = &*std::prev(after);
    return best && std::abs(best->time - time) <= kTumMaxTimeDifference ? best : nullptr;
}

/// tx ty tz qx qy qz qw from groundtruth.txt; converted and checked in read(), so a bad line
/// costs one frame.
struct TumPose {
    std::array<std::string, 7> fields;
    int lineNumber = 0;
};

struct TumFrame {
    double time = 0.0; ///< of the depth image, seconds
    fs::path depth;
    fs::path color;
    TumPose pose;      ///< unused in a sequence without groundtruth.txt
};

/// @throw FrameError naming groundtruth.txt and the line for a non-finite or non-rotation pose.
Pose toPose(const TumPose& p, const fs::path& groundtruthFile)
{
    const std::string what = fmt::format("{}:{}", groundtruthFile.string(), p.lineNumber);
    double v[7];
    for (int i = 0; i < 7; ++i)
        if (!parseNumber(p.fields[i], v[i])) throw FrameError(fmt::format("{}: '{}' is not a number", what, p.fields[i]));
    const Eigen::Vector3d translation(v[0], v[1], v[2]);
    const Eigen::Quaterniond rotation(v[6], v[3], v[4], v[5]); // Eigen takes w first
    if (!translation.allFinite() || !rotation.coeffs().allFinite())
        throw FrameError(fmt::format("{}: pose is not finite", what));
    if (std::abs(rotation.norm() - 1.0) > kQuaternionNormTolerance)
        throw FrameError(fmt::format("{}: quaternion norm {:.4f} is not 1, so not a rotation", what, rotation.norm()));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation.normalized().toRotationMatrix();
    m.topRightCorner<3, 1>() = translation;
    try {
        return toRigidPose(m, what);
    } catch (const InputError& e) {
        throw FrameError(e.what());
    }
}

class TumReader final : public SequenceReader {
public:
    /// @a groundtruthFile empty: a sequence without poses.
    TumReader(std::vector<TumFrame> frames, fs::path groundtruthFile, Intrinsics intrinsics, double depthScale)
        : mFrames(std::move(frames)), mGroundtruthFile(std::move(groundtruthFile)), mIntrinsics(intrinsics),
          mDepthScale(depthScale)
    {
    }

    std::string format() const override { return "tum"; }
    size_t size() const override { return mFrames.size(); }
    std::string frameName(size_t index) const override { return mFrames.at(index).depth.string(); }
    bool hasPoses() const override { return !mGroundtruthFile.empty(); }
    std::optional<double> timestamp(size_t index) const override { return mFrames.at(index).time; }

    RgbdFrame read(size_t index) const override
    {
        const TumFrame& f = mFrames.at(index);
        const Pose pose = hasPoses() ? toPose(f.pose, mGroundtruthFile) : Pose::Identity();
        return loadFrame(f.depth, f.color, mDepthScale, mIntrinsics, pose);
    }

private:
    std::vector<TumFrame> mFrames; ///< in depth timestamp order
    fs::path mGroundtruthFile;
    Intrinsics mIntrinsics;
    double mDepthScale;
};

} // namespace

bool detectTum(const fs::path& dir) { return isFile(dir / "depth.txt") && isFile(dir / "rgb.txt"); }

std::unique_ptr<SequenceReader> openTum(const fs::path& dir, const SequenceOptions& opts)
{
    const std::vector<TimedLine> depthLines = readTimedLines(dir / "depth.txt", 1);
    const std::vector<TimedLine> rgbLines = readTimedLines(dir / "rgb.txt", 1);
    fs::path groundtruthFile = dir / "groundtruth.txt";
    const bool hasPoses = isFile(groundtruthFile);
    std::vector<TimedLine> poseLines;
    if (hasPoses) poseLines = readTimedLines(groundtruthFile, 7);
    else {
        spdlog::info("{}: no groundtruth.txt: a sequence without camera poses", dir.string());
        groundtruthFile.clear();
    }

    std::vector<TumFrame> frames;
    size_t withoutColor = 0, withoutPose = 0;
    for (const TimedLine& d : depthLines) {
        const TimedLine* rgb = nearest(rgbLines, d.time);
        const TimedLine* pose = hasPoses ? nearest(poseLines, d.time) : nullptr;
        withoutColor += rgb == nullptr;
        withoutPose += hasPoses && pose == nullptr;
        if (!rgb || (hasPoses && !pose)) continue;
        TumFrame f;
        f.time = d.time;
        f.depth = dir / d.fields[0];
        f.color = dir / rgb->fields[0];
        if (pose) {
            std::copy_n(pose->fields.begin(), 7, f.pose.fields.begin());
            f.pose.lineNumber = pose->lineNumber;
        }
        frames.push_back(std::move(f));
    }
    if (frames.size() != depthLines.size())
        spdlog::warn("{}: dropped {} of {} depth frames with no colour image{} within {} s ({} without colour, "
                     "{} without pose)",
                     dir.string(), depthLines.size() - frames.size(), depthLines.size(), hasPoses ? " and pose" : "",
                     kTumMaxTimeDifference, withoutColor, withoutPose);

    // The ROS default intrinsics the TUM benchmark documents for use without a calibration;
    // the per-sensor (freiburg1/2/3) calibrations differ from them by a few pixels.
    const Intrinsics intrinsics = opts.intrinsics ? *opts.intrinsics : cameraPreset("primesense");
    return std::make_unique<TumReader>(std::move(frames), groundtruthFile, intrinsics, depthScale(opts, kTumDepthScale));
}

} // namespace vdbpaint::internal
