/// @file SevenScenesReader.cpp
/// @brief The "7scenes" layout: one folder of frame-NNNNNN.{depth,color,pose} files.

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"
#include "vdbpaint/io/internal/Readers.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <system_error>

namespace vdbpaint::internal {

namespace {

constexpr double kSevenScenesDepthScale = 1000.0; // depth PNGs hold millimetres

/// One frame's files; the pose is read in read(), so a bad pose fails only its own frame.
struct SevenScenesFrame {
    long number = 0;  ///< the NNNNNN of frame-NNNNNN
    fs::path depth;
    fs::path color;   ///< empty when the frame has no colour image
    fs::path pose;
};

/// The frame number of "frame-NNNNNN.depth.png" / ".depth.exr", or -1 for any other name.
long depthFrameNumber(const std::string& name)
{
    static const std::string kPrefix = "frame-";
    const size_t dot = name.find('.');
    if (name.compare(0, kPrefix.size(), kPrefix) != 0 || dot == std::string::npos || dot == kPrefix.size()) return -1;
    const std::string suffix = name.substr(dot);
    if (suffix != ".depth.png" && suffix != ".depth.exr") return -1;
    const std::string digits = name.substr(kPrefix.size(), dot - kPrefix.size());
    if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
        return -1;
    return std::stol(digits);
}

/// Focal lengths and principal point from camera-intrinsics.txt (a 3x3 K, row-major).
Intrinsics readIntrinsicsFile(const fs::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open camera intrinsics", file.string()));
    skipByteOrderMark(in);
    double k[9];
    for (int i = 0; i < 9; ++i) {
        if (!(in >> k[i]) || !std::isfinite(k[i]))
            throw InputError(fmt::format("{}: expected a 3x3 matrix K (9 numbers), found {}", file.string(), i));
    }
    if (!(k[0] > 0 && k[4] > 0))
        throw InputError(fmt::format("{}: focal lengths must be positive, got fx={} fy={}", file.string(), k[0], k[4]));
    return Intrinsics{k[0], k[4], k[2], k[5]};
}

class SevenScenesReader final : public SequenceReader {
public:
    SevenScenesReader(std::vector<SevenScenesFrame> frames, Intrinsics intrinsics, double depthScale, bool hasPoses)
        : mFrames(std::move(frames)), mIntrinsics(intrinsics), mDepthScale(depthScale), mHasPoses(hasPoses)
    {
    }

    std::string format() const override { return "7scenes"; }
    size_t size() const override { return mFrames.size(); }
    std::string frameName(size_t index) const override { return mFrames.at(index).depth.string(); }
    bool hasPoses() const override { return mHasPoses; }

    RgbdFrame read(size_t index) const override
    {
        const SevenScenesFrame& f = mFrames.at(index);
        if (!mHasPoses) return loadFrame(f.depth, f.color, mDepthScale, mIntrinsics, Pose::Identity());
        Pose pose;
        try {
            pose = readPoseFile(f.pose);
        } catch (const InputError& e) {
            throw FrameError(e.what()); // the message already names the pose file
        }
        return loadFrame(f.depth, f.color, mDepthScale, mIntrinsics, pose);
    }

private:
    std::vector<SevenScenesFrame> mFrames; ///< sorted by frame number
    Intrinsics mIntrinsics;
    double mDepthScale;
    bool mHasPoses; ///< some frame has a pose file; then every frame needs one
};

} // namespace

bool detectSevenScenes(const fs::path& dir)
{
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (depthFrameNumber(it->path().filename().string()) >= 0) return true;
    return false;
}

std::unique_ptr<SequenceReader> openSevenScenes(const fs::path& dir, const SequenceOptions& opts)
{
    // One directory scan gives every name; per-frame existence checks would cost a stat each.
    std::set<std::string> names;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());

    std::vector<SevenScenesFrame> frames;
    bool hasPoses = false;
    for (const std::string& name : names) {
        const long number = depthFrameNumber(name);
        if (number < 0) continue;
        const std::string stem = name.substr(0, name.find('.')); // "frame-NNNNNN"
        SevenScenesFrame f;
        f.number = number;
        f.depth = dir / name;
        for (const char* ext : {".color.jpg", ".color.png"})
            if (f.color.empty() && names.count(stem + ext)) f.color = dir / (stem + ext);
        f.pose = dir / (stem + ".pose.txt");
        hasPoses = hasPoses || names.count(stem + ".pose.txt") > 0;
        frames.push_back(std::move(f));
    }
    std::stable_sort(frames.begin(), frames.end(),
                     [](const SevenScenesFrame& a, const SevenScenesFrame& b) { return a.number < b.number; });
    // A frame stored both as .depth.exr and .depth.png: keep the first (".exr" sorts before ".png").
    const auto duplicates = std::unique(frames.begin(), frames.end(), [](const SevenScenesFrame& a, const SevenScenesFrame& b) {
        return a.number == b.number;
    });
    if (duplicates != frames.end()) {
        spdlog::warn("{}: {} frames have both a .depth.exr and a .depth.png; using the .exr", dir.string(),
                     std::distance(duplicates, frames.end()));
        frames.erase(duplicates, frames.end());
    }

    if (!hasPoses && !frames.empty())
        spdlog::info("{}: no frame-NNNNNN.pose.txt files: a sequence without camera poses", dir.string());

    Intrinsics intrinsics;
    const fs::path intrinsicsFile = dir / "camera-intrinsics.txt";
    if (opts.intrinsics) intrinsics = *opts.intrinsics;
    else if (isFile(intrinsicsFile)) intrinsics = readIntrinsicsFile(intrinsicsFile);
    else {
        intrinsics = cameraPreset("kinect");
        spdlog::info("{}: no camera-intrinsics.txt; using 7-Scenes' Kinect intrinsics (585, 585, 320, 240; "
                     "--intrinsics or --camera to change)", dir.string());
    }

    return std::make_unique<SevenScenesReader>(std::move(frames), intrinsics, depthScale(opts, kSevenScenesDepthScale),
                                               hasPoses);
}

} // namespace vdbpaint::internal
