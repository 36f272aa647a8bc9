#include "vdbpaint/core/Camera.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace vdbpaint {

Intrinsics parseIntrinsics(const std::string& text, const std::string& what)
{
    std::string s = text;
    for (char& c : s)
        if (c == ',') c = ' ';
    std::istringstream in(s);
    double v[4];
    for (double& x : v) {
        if (!(in >> x) || !std::isfinite(x))
            throw InputError(fmt::format("{}: expected fx,fy,cx,cy (pixels), got '{}'", what, text));
    }
    std::string rest;
    if (in >> rest)
        throw InputError(fmt::format("{}: expected exactly four numbers fx,fy,cx,cy, got '{}'", what, text));
    if (v[0] <= 0 || v[1] <= 0)
        throw InputError(fmt::format("{}: focal lengths must be positive, got '{}'", what, text));
    return Intrinsics{v[0], v[1], v[2], v[3]};
}

Intrinsics cameraPreset(const std::string& name)
{
    if (name == "primesense") return Intrinsics{525.0, 525.0, 319.5, 239.5, 640, 480};
    if (name == "kinect") return Intrinsics{585.0, 585.0, 320.0, 240.0, 640, 480};
    throw InputError(fmt::format("--camera: unknown preset '{}' (known: primesense, kinect)", name));
}

Pose toRigidPose(const Eigen::Matrix4d& m, const std::string& what)
{
    if (!m.allFinite()) throw InputError(fmt::format("{}: pose is not finite", what));
    const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
    if ((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
        std::abs(r.determinant() - 1.0) > 1e-3 || (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
        throw InputError(fmt::format("{}: pose is not a rigid transform", what));
    Pose p = Pose::Identity();
    p.linear() = r;
    p.translation() = m.topRightCorner<3, 1>();
    return p;
}

Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up)
{
    const Eigen::Vector3d z = (target - eye).normalized();
    Eigen::Vector3d x = z.cross(up);
    if (x.norm() < 1e-6) x = z.cross(Eigen::Vector3d::UnitY());
    x.normalize();
    Pose p = Pose::Identity();
    p.linear().col(0) = x;
    p.linear().col(1) = z.cross(x);
    p.linear().col(2) = z;
    p.translation() = eye;
    return p;
}

Pose readPoseFile(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open pose file", file.string()));
    skipByteOrderMark(in);
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) {
        std::string tok;
        if (!(in >> tok)) throw InputError(fmt::format("{}: expected 16 numbers (4x4 matrix), found {}", file.string(), i));
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0')
            throw InputError(fmt::format("{}: '{}' is not a number", file.string(), tok));
        m(i / 4, i % 4) = v;
    }
    return toRigidPose(m, file.string());
}

} // namespace vdbpaint
