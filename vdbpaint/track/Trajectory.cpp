#include "vdbpaint/track/Trajectory.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/PoseFile.h"
#include "vdbpaint/core/TextInput.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace vdbpaint {

namespace {

/// Quaternions printed with 4 decimals (as groundtruth.txt) are up to this far from unit length.
constexpr double kQuaternionNormTolerance = 1e-2;

std::string formatTime(double t)
{
    if (std::floor(t) == t && std::abs(t) < 1e15) return fmt::format("{}", static_cast<long long>(t));
    return fmt::format("{:.6f}", t);
}

} // namespace

void writeSevenScenesPoses(const std::filesystem::path& dir, const Trajectory& trajectory)
{
    bool frameIndices = true;
    for (const StampedPose& p : trajectory) frameIndices &= std::floor(p.time) == p.time && p.time >= 0 && p.time < 1e6;
    for (size_t n = 0; n < trajectory.size(); ++n) {
        const long long index = frameIndices ? static_cast<long long>(trajectory[n].time) : static_cast<long long>(n);
        const std::string text = poseFileText(trajectory[n].cameraToWorld);
        writeFileAtomically(dir / fmt::format("frame-{:06d}.pose.txt", index), [&](std::ostream& out) { out << text; });
    }
}

void writeTumTrajectory(const std::filesystem::path& file, const Trajectory& trajectory)
{
    writeFileAtomically(file, [&](std::ostream& out) {
        out << "# timestamp tx ty tz qx qy qz qw (camera-to-world, metres)\n";
        for (const StampedPose& p : trajectory) {
            const Eigen::Vector3d t = p.cameraToWorld.translation();
            const Eigen::Quaterniond q(p.cameraToWorld.linear());
            out << fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", formatTime(p.time), t.x(), t.y(),
                               t.z(), q.x(), q.y(), q.z(), q.w());
        }
    });
}

Trajectory readTumTrajectory(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open trajectory", file.string()));
    skipByteOrderMark(in);
    Trajectory trajectory;
    int lineNumber = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNumber;
        std::istringstream tokens(line);
        std::vector<std::string> fields;
        for (std::string t; tokens >> t;) fields.push_back(t);
        if (fields.empty() || fields[0][0] == '#') continue;
        const std::string where = fmt::format("{}:{}", file.string(), lineNumber);
        if (fields.size() != 8)
            throw InputError(fmt::format("{}: expected 8 numbers (t tx ty tz qx qy qz qw), found {} fields", where, fields.size()));
        double v[8];
        for (int i = 0; i < 8; ++i) {
            char* end = nullptr;
            v[i] = std::strtod(fields[size_t(i)].c_str(), &end);
            if (end == fields[size_t(i)].c_str() || *end != '\0' || !std::isfinite(v[i]))
                throw InputError(fmt::format("{}: '{}' is not a finite number", where, fields[size_t(i)]));
        }
        const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
        if (std::abs(q.norm() - 1.0) > kQuaternionNormTolerance)
            throw InputError(fmt::format("{}: quaternion norm {:.4f} is not 1, so not a rotation", where, q.norm()));
        StampedPose pose;
        pose.time = v[0];
        pose.cameraToWorld.linear() = q.normalized().toRotationMatrix();
        pose.cameraToWorld.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
        trajectory.push_back(pose);
    }
    if (trajectory.empty()) throw InputError(fmt::format("{}: no poses (expected lines 't tx ty tz qx qy qz qw')", file.string()));
    return trajectory;
}

} // namespace vdbpaint
