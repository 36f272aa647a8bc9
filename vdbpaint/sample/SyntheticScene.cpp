#include "vdbpaint/sample/SyntheticScene.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/ImageFile.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>

namespace vdbpaint::sample {

namespace internal {

enum class Shape { Box, Sphere, Cylinder, Plane };
enum class Pattern { Plain, Checker, Stripes, Noise };

struct Texture {
    Pattern pattern = Pattern::Plain;
    double scale = 1.0;   ///< checker cell / noise feature size / stripe pair period, metres
    int axis = 0;         ///< stripes: the coordinate they vary along
    double amplitude = 0; ///< noise: relative brightness variation
    Eigen::Vector3f color2 = Eigen::Vector3f::Zero();
};

struct Primitive {
    Shape shape = Shape::Box;
    /// Box: the box. Plane: the rectangle (flat along `axis`). Sphere, cylinder: their bounds,
    /// used to skip the exact test for rays that miss them.
    Eigen::AlignedBox3d bounds;
    Eigen::Vector3d center = Eigen::Vector3d::Zero(); ///< sphere centre; cylinder axis at (x, y)
    double radius = 0;
    int axis = 2; ///< plane: the axis it is flat along
    Eigen::Vector3f color = Eigen::Vector3f::Zero();
    Texture texture;
    int classId = 0, instanceId = 0;
};

struct OrbitPath {
    Eigen::Vector2d center{0.0, 0.0};
    double radius = 1.7;
    double height = 1.5;
    double heightVariation = 0.15;
    Eigen::Vector3d target{0.0, 0.0, 0.5};
};

/// The primitives of one instance, contiguous in SceneData::primitives, and their joint bounds:
/// a ray that misses the bounds skips them all (a chair is six boxes).
struct InstanceGroup {
    Eigen::AlignedBox3d bounds;
    size_t begin = 0, end = 0;
};

struct SceneData {
    ClassTable classes;
    std::vector<Primitive> primitives; ///< sorted by instance id
    std::vector<InstanceGroup> groups;
    OrbitPath path;
};

} // namespace internal

namespace {

using internal::OrbitPath;
using internal::Pattern;
using internal::Primitive;
using internal::SceneData;
using internal::Shape;
using internal::Texture;
using json = nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Parsing. Every error names the source (file) and the element ("primitive 3 (box)").

class JsonReader {
public:
    JsonReader(const std::string& what, std::string where) : mWhat(what), mWhere(std::move(where)) {}

    [[noreturn]] void fail(const std::string& message) const
    {
        throw InputError(fmt::format("{}: {}: {}", mWhat, mWhere, message));
    }

    const json& field(const json& obj, const char* key) const
    {
        const auto it = obj.find(key);
        if (it == obj.end()) fail(fmt::format("missing field '{}'", key));
        return *it;
    }

    double number(const json& obj, const char* key) const { return toNumber(field(obj, key), key); }

    double positive(const json& obj, const char* key) const
    {
        const double v = number(obj, key);
        if (v <= 0) fail(fmt::format("'{}' must be positive, got {}", key, v));
        return v;
    }

    int integer(const json& obj, const char* key, int lo, int hi) const
    {
        const json& v = field(obj, key);
        if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
            fail(fmt::format("'{}' must be an integer in {}..{}, got {}", key, lo, hi, v.dump()));
        return v.get<int>();
    }

    std::string string(const json& obj, const char* key) const
    {
        const json& v = field(obj, key);
        if (!v.is_string()) fail(fmt::format("'{}' must be a string, got {}", key, v.dump()));
        return v.get<std::string>();
    }

    template <int N>
    Eigen::Matrix<double, N, 1> vector(const json& obj, const char* key) const
    {
        const json& v = field(obj, key);
        if (!v.is_array() || v.size() != N) fail(fmt::format("'{}' must be an array of {} numbers, got {}", key, N, v.dump()));
        Eigen::Matrix<double, N, 1> out;
        for (int i = 0; i < N; ++i) out[i] = toNumber(v[i], key);
        return out;
    }

    /// A 0-255 RGB triple.
    std::array<uint8_t, 3> rgb8(const json& obj, const char* key) const
    {
        const Eigen::Vector3d c = vector<3>(obj, key);
        if ((c.array() < 0).any() || (c.array() > 255).any())
            fail(fmt::format("'{}' must hold three values in 0..255", key));
        return {uint8_t(std::lround(c[0])), uint8_t(std::lround(c[1])), uint8_t(std::lround(c[2]))};
    }

    /// A 0-255 RGB triple as 0..1 floats.
    Eigen::Vector3f color(const json& obj, const char* key) const
    {
        const auto c = rgb8(obj, key);
        return Eigen::Vector3f(c[0], c[1], c[2]) / 255.0f;
    }

    int axis(const json& obj, const char* key) const
    {
        const std::string a = string(obj, key);
        if (a == "x") return 0;
        if (a == "y") return 1;
        if (a == "z") return 2;
        fail(fmt::format("'{}' must be \"x\", \"y\" or \"z\", got \"{}\"", key, a));
    }

private:
    double toNumber(const json& v, const char* key) const
    {
        if (!v.is_number() || !std::isfinite(v.get<double>()))
            fail(fmt::format("'{}' must be a finite number, got {}", key, v.dump()));
        return v.get<double>();
    }

    const std::string& mWhat;
    std::string mWhere;
};

/// The "classes" list as a ClassTable, which checks the names. Classes are added in id order, so
/// the listed id 0 replaces the table's default background before any other class is checked
/// against its name.
ClassTable parseClasses(const json& root, const std::string& what)
{
    const JsonReader top(what, "scene");
    const json& list = top.field(root, "classes");
    if (!list.is_array()) top.fail("'classes' must be an array");
    std::map<int, std::pair<ClassInfo, std::string>> byId; // id -> class, its place for errors
    for (size_t i = 0; i < list.size(); ++i) {
        const std::string where = fmt::format("class {}", i);
        const JsonReader in(what, where);
        if (!list[i].is_object()) in.fail("must be an object");
        ClassInfo c;
        c.id = in.integer(list[i], "id", 0, ClassTable::kMaxId);
        c.name = in.string(list[i], "name");
        c.color = in.rgb8(list[i], "color");
        if (byId.count(c.id)) in.fail(fmt::format("id {} is used twice", c.id));
        const int id = c.id;
        byId.emplace(id, std::make_pair(std::move(c), fmt::format("{}: {}", what, where)));
    }
    if (!byId.count(0)) top.fail("'classes' must include id 0 (background, no surface)");
    ClassTable table;
    for (auto& [id, entry] : byId) table.insert(std::move(entry.first), entry.second);
    return table;
}

Texture parseTexture(const json& obj, const JsonReader& in)
{
    Texture t;
    const auto it = obj.find("texture");
    if (it == obj.end()) return t;
    if (!it->is_object()) in.fail("'texture' must be an object");
    const std::string type = in.string(*it, "type");
    if (type == "plain") {
        t.pattern = Pattern::Plain;
    } else if (type == "checker") {
        t.pattern = Pattern::Checker;
        t.scale = in.positive(*it, "scale");
        t.color2 = in.color(*it, "color2");
    } else if (type == "stripes") {
        t.pattern = Pattern::Stripes;
        t.axis = in.axis(*it, "axis");
        t.scale = in.positive(*it, "period");
        t.color2 = in.color(*it, "color2");
    } else if (type == "noise") {
        t.pattern = Pattern::Noise;
        t.scale = in.positive(*it, "scale");
        t.amplitude = in.number(*it, "amplitude");
        if (t.amplitude < 0 || t.amplitude > 1) in.fail("texture 'amplitude' must be in 0..1");
    } else {
        in.fail(fmt::format("unknown texture type \"{}\" (known: plain, checker, stripes, noise)", type));
    }
    return t;
}

Primitive parsePrimitive(const json& obj, size_t index, const ClassTable& classes, const std::string& what)
{
    const JsonReader first(what, fmt::format("primitive {}", index));
    if (!obj.is_object()) first.fail("must be an object");
    const std::string type = first.string(obj, "type");
    const JsonReader in(what, fmt::format("primitive {} ({})", index, type));
    Primitive p;
    if (type == "box") {
        p.shape = Shape::Box;
        p.bounds = Eigen::AlignedBox3d(in.vector<3>(obj, "min"), in.vector<3>(obj, "max"));
        if ((p.bounds.sizes().array() <= 0).any()) in.fail("'max' must exceed 'min' in every coordinate");
    } else if (type == "sphere") {
        p.shape = Shape::Sphere;
        p.center = in.vector<3>(obj, "center");
        p.radius = in.positive(obj, "radius");
        p.bounds = Eigen::AlignedBox3d(p.center.array() - p.radius, p.center.array() + p.radius);
    } else if (type == "cylinder") {
        p.shape = Shape::Cylinder;
        const Eigen::Vector2d xy = in.vector<2>(obj, "center");
        p.radius = in.positive(obj, "radius");
        const double zmin = in.number(obj, "zmin"), zmax = in.number(obj, "zmax");
        if (zmax <= zmin) in.fail("'zmax' must exceed 'zmin'");
        p.center = Eigen::Vector3d(xy.x(), xy.y(), zmin);
        p.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(xy.x() - p.radius, xy.y() - p.radius, zmin),
                                       Eigen::Vector3d(xy.x() + p.radius, xy.y() + p.radius, zmax));
    } else if (type == "plane") {
        p.shape = Shape::Plane;
        p.axis = in.axis(obj, "axis");
        const double offset = in.number(obj, "offset");
        const Eigen::Vector2d lo = in.vector<2>(obj, "min"), hi = in.vector<2>(obj, "max");
        if ((hi.array() <= lo.array()).any()) in.fail("'max' must exceed 'min' in both coordinates");
        Eigen::Vector3d lo3, hi3;
        for (int i = 0, k = 0; i < 3; ++i) {
            if (i == p.axis) {
                lo3[i] = hi3[i] = offset;
            } else {
                lo3[i] = lo[k];
                hi3[i] = hi[k++];
            }
        }
        p.bounds = Eigen::AlignedBox3d(lo3, hi3);
    } else {
        in.fail(fmt::format("unknown primitive type \"{}\" (known: box, sphere, cylinder, plane)", type));
    }
    p.classId = in.integer(obj, "class", 1, ClassTable::kMaxId);
    if (!classes.contains(p.classId)) in.fail(fmt::format("class {} is not in 'classes'", p.classId));
    p.instanceId = in.integer(obj, "instance", 1, 65535);
    p.color = in.color(obj, "color");
    p.texture = parseTexture(obj, in);
    return p;
}

OrbitPath parseOrbit(const json& root, const std::string& what)
{
    OrbitPath path;
    const auto it = root.find("camera_path");
    if (it == root.end()) return path;
    const JsonReader in(what, "camera_path");
    if (!it->is_object()) in.fail("must be an object");
    path.center = in.vector<2>(*it, "center");
    path.radius = in.positive(*it, "radius");
    path.height = in.number(*it, "height");
    path.heightVariation = in.number(*it, "height_variation");
    path.target = in.vector<3>(*it, "target");
    // Keeps the view direction away from vertical, where "up" would not define the image x axis.
    if ((path.target.head<2>() - path.center).norm() > 0.5 * path.radius)
        in.fail("'target' must lie within half the radius of the orbit's centre");
    return path;
}

// ---------------------------------------------------------------------------------------------
// Ray casting.

constexpr double kMinDistance = 1e-9; // ignores hits at the ray origin itself

struct SurfaceHit {
    double distance;
    Eigen::Vector3d normal; // unit, not yet oriented
};

struct Ray {
    Ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d) : origin(o), dir(d), invDir(d.cwiseInverse()) {}
    Eigen::Vector3d origin, dir;
    Eigen::Vector3d invDir; ///< 1 / dir, infinite for a zero component (slab tests multiply by it)
};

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

/// Whether the ray enters @a box (or starts inside it) nearer than @a maxDistance: a cheap
/// rejection before exact tests.
bool reachesBox(const Eigen::AlignedBox3d& box, const Ray& ray, double maxDistance)
{
    double tNear, tFar;
    int nearAxis, farAxis;
    return slab(box, ray, tNear, tFar, nearAxis, farAxis) && tNear < maxDistance;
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

// ---------------------------------------------------------------------------------------------
// Textures and shading.

/// Textures are looked up this far inside the surface, so cell boundaries that coincide with a
/// face (a checker on the z = 0 floor) do not flicker with rounding.
constexpr double kTextureInset = 1e-5;

uint64_t splitMix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

double latticeValue(int64_t x, int64_t y, int64_t z)
{
    const uint64_t h = splitMix64(splitMix64(splitMix64(uint64_t(x)) ^ uint64_t(y)) ^ uint64_t(z));
    return double(h >> 11) * 0x1.0p-53;
}

/// Smooth value noise in 0..1 with unit feature size.
double valueNoise(const Eigen::Vector3d& q)
{
    const Eigen::Vector3d cell = q.array().floor();
    const Eigen::Vector3d f = q - cell;
    const Eigen::Vector3d w = f.array() * f.array() * (3.0 - 2.0 * f.array());
    const auto x = int64_t(cell.x()), y = int64_t(cell.y()), z = int64_t(cell.z());
    double sum = 0;
    for (int corner = 0; corner < 8; ++corner) {
        const int dx = corner & 1, dy = (corner >> 1) & 1, dz = corner >> 2;
        const double weight = (dx ? w.x() : 1 - w.x()) * (dy ? w.y() : 1 - w.y()) * (dz ? w.z() : 1 - w.z());
        sum += weight * latticeValue(x + dx, y + dy, z + dz);
    }
    return sum;
}

Eigen::Vector3f albedo(const Primitive& p, const Eigen::Vector3d& q)
{
    const Texture& t = p.texture;
    switch (t.pattern) {
    case Pattern::Plain: return p.color;
    case Pattern::Checker: {
        const Eigen::Vector3d cell = (q / t.scale).array().floor();
        return (int64_t(cell.sum()) & 1) ? t.color2 : p.color;
    }
    case Pattern::Stripes: return (int64_t(std::floor(2.0 * q[t.axis] / t.scale)) & 1) ? t.color2 : p.color;
    case Pattern::Noise: {
        const Eigen::Vector3d s = q / t.scale;
        const double n = 0.65 * valueNoise(s) + 0.35 * valueNoise(2.0 * s + Eigen::Vector3d(17.3, 5.1, 9.7));
        return (p.color * float(1.0 + t.amplitude * (2.0 * n - 1.0))).cwiseMax(0.0f).cwiseMin(1.0f);
    }
    }
    return p.color;
}

/// Ambient plus one directional light from above: fixed in the world, so every view sees the
/// same colour at a point (fusion averages colours across views).
float shading(const Eigen::Vector3d& normal)
{
    static const Eigen::Vector3d toLight = Eigen::Vector3d(0.35, 0.25, 1.0).normalized();
    return float(0.55 + 0.45 * std::max(0.0, normal.dot(toLight)));
}

// ---------------------------------------------------------------------------------------------
// Kinect-like sensor model, after Nguyen, Izadi & Lovell, "Modeling Kinect Sensor Noise for
// Improved 3D Reconstruction and Tracking", 3DIMPVT 2012:
// - axial noise N(0, sigma(z)) along the optical axis, sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m
//   (their fit for incidence angles up to ~60 deg; the growth towards 90 deg is replaced by the
//   grazing-angle dropout below);
// - no depth where the ray meets the surface at more than 80 deg from its normal;
// - dropout at depth discontinuities: the structured-light matcher fails on windows that mix
//   foreground and background, so a pixel next to a jump of more than 5 % of its depth (or next to
//   no surface at all) is lost with probability 1/2;
// - depth quantised to 1 mm (the PNG's unit) and limited to the 0.3-5 m working range.
// Colour stays exact: it is ground truth for colour fusion, and sensor colour noise would only
// average out.

constexpr double kMaxIncidenceDeg = 80.0;
constexpr double kEdgeRelativeJump = 0.05;
constexpr double kEdgeDropoutProbability = 0.5;
constexpr double kMinRange = 0.3, kMaxRange = 5.0;

bool nextToDepthEdge(const cv::Mat& clean, int u, int v)
{
    const float z = clean.at<float>(v, u);
    const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= clean.cols || vv >= clean.rows) continue;
        const float zn = clean.at<float>(vv, uu);
        if (zn <= 0 || std::abs(zn - z) > kEdgeRelativeJump * z) return true;
    }
    return false;
}

/// Turns frame.depth (a copy of cleanDepth) into sensor measurements. Draws from
/// @a rng in pixel order, so the result depends only on the generator's state.
void applySensorNoise(RenderedFrame& frame, const cv::Mat& incidenceCos, std::mt19937_64& rng)
{
    const double minCos = std::cos(kMaxIncidenceDeg * M_PI / 180.0);
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int v = 0; v < frame.depth.rows; ++v) {
        float* depth = frame.depth.ptr<float>(v);
        const float* cosRow = incidenceCos.ptr<float>(v);
        for (int u = 0; u < frame.depth.cols; ++u) {
            const double z = depth[u];
            if (z <= 0) continue;
            double measured = z + kinectAxialSigma(z) * gauss(rng);
            if (cosRow[u] < minCos) measured = 0;
            if (nextToDepthEdge(frame.cleanDepth, u, v) && uniform(rng) < kEdgeDropoutProbability) measured = 0;
            measured = std::round(measured * 1000.0) / 1000.0;
            depth[u] = (measured >= kMinRange && measured <= kMaxRange) ? float(measured) : 0.0f;
        }
    }
}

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

std::string poseText(const Pose& pose)
{
    const Eigen::Matrix4d m = pose.matrix();
    std::string text;
    for (int r = 0; r < 4; ++r)
        text += fmt::format("{:.9e} {:.9e} {:.9e} {:.9e}\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
    return text;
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
    json root;
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
        throw InputError(fmt::format("{}: invalid JSON: {}", what, e.what()));
    }
    if (!root.is_object()) throw InputError(fmt::format("{}: a scene description must be a JSON object", what));
    auto data = std::make_shared<SceneData>();
    data->classes = parseClasses(root, what);
    const JsonReader top(what, "scene");
    const json& primitives = top.field(root, "primitives");
    if (!primitives.is_array() || primitives.empty()) top.fail("'primitives' must be a non-empty array");
    for (size_t i = 0; i < primitives.size(); ++i)
        data->primitives.push_back(parsePrimitive(primitives[i], i, data->classes, what));
    std::stable_sort(data->primitives.begin(), data->primitives.end(),
                     [](const Primitive& a, const Primitive& b) { return a.instanceId < b.instanceId; });
    for (size_t i = 0; i < data->primitives.size(); ++i) {
        const Primitive& p = data->primitives[i];
        if (data->groups.empty() || data->primitives[data->groups.back().begin].instanceId != p.instanceId)
            data->groups.push_back({p.bounds, i, i});
        data->groups.back().bounds.extend(p.bounds);
        data->groups.back().end = i + 1;
    }
    data->path = parseOrbit(root, what);
    return SyntheticScene(std::move(data));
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
    if (noise) applySensorNoise(frame, incidenceCos, rng);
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

double kinectAxialSigma(double z)
{
    return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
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
        writeTextFile(frameFile(dir, i, "pose.txt"), poseText(poses[size_t(i)]));
        if (progress) {
            const std::lock_guard<std::mutex> lock(progressMutex);
            progress(++framesDone);
        }
    });
}

} // namespace vdbpaint::sample
