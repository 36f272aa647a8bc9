#pragma once
// Depth frames of analytic shapes (a plane, a sphere) rendered exactly, for fusion fixtures.
#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/io/RgbdFrame.h"
#include "vdbpaint/scene/Scene.h"

#include <cmath>
#include <optional>
#include <vector>

namespace vdbpaint::test {

inline Intrinsics testCamera(int w = 320, int h = 240)
{
    return Intrinsics{w * 585.0 / 640.0, w * 585.0 / 640.0, w / 2.0, h / 2.0, w, h};
}

/// Renders depth (and a flat colour) of the surface hit by @a hit(origin, dir) -> distance along the ray.
template <typename HitFn>
RgbdFrame renderFrame(const Intrinsics& k, const Pose& cameraToWorld, HitFn hit, cv::Vec3b rgb = {200, 100, 50})
{
    RgbdFrame f;
    f.intrinsics = k;
    f.cameraToWorld = cameraToWorld;
    f.name = "analytic";
    f.depth = cv::Mat::zeros(k.height, k.width, CV_32FC1);
    f.color = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(rgb[0], rgb[1], rgb[2]));
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
            const Eigen::Vector3d rc((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
            const Eigen::Vector3d dir = cameraToWorld.linear() * rc.normalized();
            const std::optional<double> t = hit(cameraToWorld.translation(), dir);
            if (t) f.depth.at<float>(v, u) = static_cast<float>(*t / rc.norm());
        }
    return f;
}

/// Plane n.x = d (n unit): distance along the ray, if in front.
inline auto planeHit(const Eigen::Vector3d& n, double d)
{
    return [n, d](const Eigen::Vector3d& o, const Eigen::Vector3d& dir) -> std::optional<double> {
        const double den = n.dot(dir);
        if (std::abs(den) < 1e-9) return std::nullopt;
        const double t = (d - n.dot(o)) / den;
        if (t <= 0) return std::nullopt;
        return t;
    };
}

inline auto sphereHit(const Eigen::Vector3d& c, double r)
{
    return [c, r](const Eigen::Vector3d& o, const Eigen::Vector3d& dir) -> std::optional<double> {
        const Eigen::Vector3d oc = o - c;
        const double b = oc.dot(dir), q = oc.squaredNorm() - r * r, disc = b * b - q;
        if (disc < 0) return std::nullopt;
        const double t = -b - std::sqrt(disc);
        if (t <= 0) return std::nullopt;
        return t;
    };
}

/// @a frames fused at 1 cm voxels, 4 cm truncation, default fusion settings.
inline Scene fusedCentimetreScene(const std::vector<RgbdFrame>& frames)
{
    Scene scene(0.01, 0.04);
    TsdfIntegrator fusion(scene, FusionParams{});
    for (const RgbdFrame& frame : frames) fusion.integrate(frame);
    fusion.flush();
    return scene;
}

} // namespace vdbpaint::test
