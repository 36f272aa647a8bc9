#include "vdbpaint/sample/internal/RayCast.h"

#include <cmath>
#include <limits>
#include <utility>

namespace vdbpaint::sample::internal {

namespace {

constexpr double kMinDistance = 1e-9; // ignores hits at the ray origin itself

/// Slab test: whether the ray overlaps @a box at some t in (kMinDistance, inf), with [tNear,
/// tFar] the overlap and near/farAxis the faces it enters and leaves through.
bool slab(const Eigen::AlignedBox3d& box, const Ray& ray, double& tNear, double& tFar, int& nearAxis, int& farAxis)
{
    tNear = -std::numeric_limits<double>::infinity();
    tFar = std::numeric_limits<double>::infinity();
    nearAxis = farAxis = 0;
    for (int i = 0; i < 3; ++i) {
        if (ray.dir[i] == 0.0) {
            if (ray.origin[i] < box.min()[i] || ray.origin[i] > box.max()[i]) return false;
            continue;
        }
        double t0 = (box.min()[i] - ray.origin[i]) * ray.invDir[i], t1 = (box.max()[i] - ray.origin[i]) * ray.invDir[i];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > tNear) {
            tNear = t0;
            nearAxis = i;
        }
        if (t1 < tFar) {
            tFar = t1;
            farAxis = i;
        }
        if (tNear > tFar) return false;
    }
    return tFar > kMinDistance;
}

std::optional<SurfaceHit> intersectBox(const Primitive& p, const Ray& ray, double maxDistance)
{
    double tNear, tFar;
    int nearAxis, farAxis;
    if (!slab(p.bounds, ray, tNear, tFar, nearAxis, farAxis)) return std::nullopt;
    // From inside a box the surface seen is the exit face.
    const bool inside = tNear <= kMinDistance;
    const double t = inside ? tFar : tNear;
    if (t >= maxDistance) return std::nullopt;
    SurfaceHit hit{t, Eigen::Vector3d::Zero()};
    hit.normal[inside ? farAxis : nearAxis] = 1.0;
    return hit;
}

std::optional<SurfaceHit> intersectSphere(const Primitive& p, const Ray& ray, double maxDistance)
{
    const Eigen::Vector3d& d = ray.dir;
    const Eigen::Vector3d oc = ray.origin - p.center;
    const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - p.radius * p.radius;
    const double disc = b * b - a * c;
    if (disc < 0) return std::nullopt;
    const double s = std::sqrt(disc);
    double t = (-b - s) / a;
    if (t <= kMinDistance) t = (-b + s) / a;
    if (t <= kMinDistance || t >= maxDistance) return std::nullopt;
    return SurfaceHit{t, (oc + t * d) / p.radius};
}

std::optional<SurfaceHit> intersectCylinder(const Primitive& p, const Ray& ray, double maxDistance)
{
    const Eigen::Vector3d &o = ray.origin, &d = ray.dir;
    const double zmin = p.bounds.min().z(), zmax = p.bounds.max().z();
    const double ox = o.x() - p.center.x(), oy = o.y() - p.center.y(), r2 = p.radius * p.radius;
    std::optional<SurfaceHit> best;
    double bestT = maxDistance;
    const double a = d.x() * d.x() + d.y() * d.y();
    if (a > 0) {
        const double b = ox * d.x() + oy * d.y(), c = ox * ox + oy * oy - r2;
        const double disc = b * b - a * c;
        if (disc >= 0) {
            const double s = std::sqrt(disc);
            for (const double t : {(-b - s) / a, (-b + s) / a}) {
                const double z = o.z() + t * d.z();
                if (t > kMinDistance && t < bestT && z >= zmin && z <= zmax) {
                    bestT = t;
                    best = SurfaceHit{t, Eigen::Vector3d(ox + t * d.x(), oy + t * d.y(), 0.0) / p.radius};
                    break;
                }
            }
        }
    }
    if (d.z() != 0) {
        for (const double zc : {zmin, zmax}) {
            const double t = (zc - o.z()) / d.z();
            const double x = ox + t * d.x(), y = oy + t * d.y();
            if (t > kMinDistance && t < bestT && x * x + y * y <= r2) {
                bestT = t;
                best = SurfaceHit{t, Eigen::Vector3d::UnitZ()};
            }
        }
    }
    return best;
}

std::optional<SurfaceHit> intersectPlane(const Primitive& p, const Ray& ray, double maxDistance)
{
    const Eigen::Vector3d &o = ray.origin, &d = ray.dir;
    const int k = p.axis;
    if (d[k] == 0) return std::nullopt;
    const double t = (p.bounds.min()[k] - o[k]) / d[k];
    if (t <= kMinDistance || t >= maxDistance) return std::nullopt;
    const Eigen::Vector3d x = o + t * d;
    for (int i = 0; i < 3; ++i)
        if (i != k && (x[i] < p.bounds.min()[i] || x[i] > p.bounds.max()[i])) return std::nullopt;
    return SurfaceHit{t, Eigen::Vector3d::Unit(k)};
}

} // namespace

bool reachesBox(const Eigen::AlignedBox3d& box, const Ray& ray, double maxDistance)
{
    double tNear, tFar;
    int nearAxis, farAxis;
    return slab(box, ray, tNear, tFar, nearAxis, farAxis) && tNear < maxDistance;
}

std::optional<SurfaceHit> intersectPrimitive(const Primitive& p, const Ray& ray, double maxDistance)
{
    switch (p.shape) {
    case Shape::Box: return intersectBox(p, ray, maxDistance);
    case Shape::Plane: return intersectPlane(p, ray, maxDistance);
    case Shape::Sphere:
        return reachesBox(p.bounds, ray, maxDistance) ? intersectSphere(p, ray, maxDistance) : std::nullopt;
    case Shape::Cylinder:
        return reachesBox(p.bounds, ray, maxDistance) ? intersectCylinder(p, ray, maxDistance) : std::nullopt;
    }
    return std::nullopt;
}

} // namespace vdbpaint::sample::internal
