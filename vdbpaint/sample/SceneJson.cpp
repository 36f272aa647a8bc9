#include "vdbpaint/sample/internal/SceneJson.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

namespace vdbpaint::sample::internal {

namespace {

using json = nlohmann::json;

/// Reads the fields of one element; every error names the source (file) and the element.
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

/// Sorts @a data's primitives by instance (keeping their order within one) and groups them.
void groupByInstance(SceneData& data)
{
    std::stable_sort(data.primitives.begin(), data.primitives.end(),
                     [](const Primitive& a, const Primitive& b) { return a.instanceId < b.instanceId; });
    for (size_t i = 0; i < data.primitives.size(); ++i) {
        const Primitive& p = data.primitives[i];
        if (data.groups.empty() || data.primitives[data.groups.back().begin].instanceId != p.instanceId)
            data.groups.push_back({p.bounds, i, i});
        data.groups.back().bounds.extend(p.bounds);
        data.groups.back().end = i + 1;
    }
}

} // namespace

std::shared_ptr<const SceneData> parseSceneJson(const std::string& text, const std::string& what)
{
    json root;
    try {
        root = json::parse(text);
    } catch (const json::exception& e) { // parse_error, and out_of_range for a number that overflows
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
    groupByInstance(*data);
    data->path = parseOrbit(root, what);
    return data;
}

} // namespace vdbpaint::sample::internal
