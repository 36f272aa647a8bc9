/// @file RedwoodReader.cpp
/// @brief The "redwood" layout (Redwood, ICL-NUIM, Open3D): depth/, image/ or color/, trajectory.log.

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"
#include "vdbpaint/io/internal/Readers.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vdbpaint::internal {

namespace {

constexpr double kRedwoodDepthScale = 1000.0; // depth PNGs hold millimetres

/// The camera-to-world matrices of a Redwood .log file, in file order. Each entry is a line of
/// three integers ("id id id+1") followed by four rows of the 4x4 matrix. The matrices are checked
/// for rigidity only when their frame is read, so one bad entry costs one frame.
/// @throw InputError naming the file and line when the file is unreadable or not in this layout.
std::vector<Eigen::Matrix4d> readTrajectoryLog(const fs::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open trajectory", file.string()));
    skipByteOrderMark(in);
    std::vector<Eigen::Matrix4d> poses;
    Eigen::Matrix4d m;
    int row = -1; // -1: expecting an entry's header line, 0..3: expecting that matrix row
    int lineNumber = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNumber;
        std::istringstream tokens(line);
        std::vector<std::string> values;
        for (std::string t; tokens >> t;) values.push_back(t);
        if (values.empty()) continue;
        const size_t expected = row < 0 ? 3 : 4;
        if (values.size() != expected)
            throw InputError(fmt::format("{}:{}: expected {} numbers ({}), found {}", file.string(), lineNumber, expected,
                                         row < 0 ? "an entry header 'id id id+1'" : "a matrix row", values.size()));
        for (size_t c = 0; c < values.size(); ++c) {
            char* end = nullptr;
            // strtod accepts "nan"/"inf": they parse here and are reported for their frame in read().
            const double v = std::strtod(values[c].c_str(), &end);
            if (end == values[c].c_str() || *end != '\0')
                throw InputError(fmt::format("{}:{}: '{}' is not a number", file.string(), lineNumber, values[c]));
            if (row >= 0) m(row, int(c)) = v;
        }
        if (++row == 4) {
            poses.push_back(m);
            row = -1;
        }
    }
    if (row >= 0)
        throw InputError(fmt::format("{}: entry {} is incomplete (file ends after {} of 4 matrix rows)", file.string(),
                                     poses.size(), row));
    return poses;
}

class RedwoodReader final : public SequenceReader {
public:
    RedwoodReader(std::vector<fs::path> depth, std::vector<fs::path> color, std::vector<Eigen::Matrix4d> poses,
                  fs::path trajectoryFile, Intrinsics intrinsics, double depthScale)
        : mDepth(std::move(depth)), mColor(std::move(color)), mPoses(std::move(poses)),
          mTrajectoryFile(std::move(trajectoryFile)), mIntrinsics(intrinsics), mDepthScale(depthScale)
    {
    }

    std::string format() const override { return "redwood"; }
    size_t size() const override { return mDepth.size(); }
    std::string frameName(size_t index) const override { return mDepth.at(index).string(); }
    bool hasPoses() const override { return !mTrajectoryFile.empty(); }

    RgbdFrame read(size_t index) const override
    {
        Pose pose;
        try {
            pose = toRigidPose(mPoses.at(index), fmt::format("{} entry {}", mTrajectoryFile.string(), index));
        } catch (const InputError& e) {
            throw FrameError(e.what());
        }
        const fs::path color = index < mColor.size() ? mColor[index] : fs::path();
        return loadFrame(mDepth[index], color, mDepthScale, mIntrinsics, pose);
    }

private:
    std::vector<fs::path> mDepth;        ///< depth/ sorted by name, one per frame
    std::vector<fs::path> mColor;        ///< image/ or color/ sorted by name, paired by position
    std::vector<Eigen::Matrix4d> mPoses; ///< trajectory.log entries in file order, one per frame
    fs::path mTrajectoryFile;            ///< empty in a sequence without poses (identity entries)
    Intrinsics mIntrinsics;
    double mDepthScale;
};

} // namespace

bool detectRedwood(const fs::path& dir)
{
    // Without trajectory.log a depth/ folder beside image/ or color/ is enough; TUM's folders are
    // depth/ and rgb/ with depth.txt.
    if (!isFolder(dir / "depth")) return false;
    if (isFile(dir / "trajectory.log")) return true;
    return (isFolder(dir / "image") || isFolder(dir / "color")) && !isFile(dir / "depth.txt");
}

std::unique_ptr<SequenceReader> openRedwood(const fs::path& dir, const SequenceOptions& opts)
{
    std::vector<fs::path> depth = listFiles(dir / "depth", kDepthExtensions);
    const fs::path colorDir = isFolder(dir / "image") ? dir / "image" : dir / "color";
    std::vector<fs::path> color = listFiles(colorDir, kColorExtensions);
    fs::path trajectoryFile = dir / "trajectory.log";
    std::vector<Eigen::Matrix4d> poses;
    if (isFile(trajectoryFile)) {
        poses = readTrajectoryLog(trajectoryFile);
    } else {
        spdlog::info("{}: no trajectory.log: a sequence without camera poses", dir.string());
        trajectoryFile.clear();
        poses.assign(depth.size(), Eigen::Matrix4d::Identity());
    }

    const size_t frameCount = std::min(depth.size(), poses.size());
    if (depth.size() != poses.size())
        spdlog::warn("{}: {} depth images but {} trajectory entries; using the first {}", dir.string(), depth.size(),
                     poses.size(), frameCount);
    if (color.empty())
        spdlog::warn("{}: no colour images in image/ or color/; frames will have depth only", dir.string());
    else if (color.size() != depth.size())
        spdlog::warn("{}: {} colour images but {} depth images; pairing them by sorted position", dir.string(),
                     color.size(), depth.size());

    depth.resize(frameCount);
    poses.resize(frameCount);

    const Intrinsics intrinsics = opts.intrinsics ? *opts.intrinsics : cameraPreset("primesense");
    return std::make_unique<RedwoodReader>(std::move(depth), std::move(color), std::move(poses), trajectoryFile,
                                           intrinsics, depthScale(opts, kRedwoodDepthScale));
}

} // namespace vdbpaint::internal
