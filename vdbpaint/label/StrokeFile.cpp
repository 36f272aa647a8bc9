#include "vdbpaint/label/StrokeFile.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vdbpaint {

namespace {

/// One line of a strokes file split into fields, with its location for messages.
struct Line {
    std::vector<std::string> fields;
    std::string where; ///< "<source>:<line>"

    [[noreturn]] void fail(const std::string& problem) const { throw InputError(fmt::format("{}: {}", where, problem)); }

    double number(size_t i, const char* what) const
    {
        const std::string& s = fields[i];
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end != '\0' || !std::isfinite(v)) fail(fmt::format("{} '{}' is not a finite number", what, s));
        return v;
    }

    int classId(size_t i, const ClassTable& classes) const
    {
        const std::string& s = fields[i];
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (end == s.c_str() || *end != '\0') fail(fmt::format("class id '{}' is not an integer", s));
        if (v < 0 || v > ClassTable::kMaxId || !classes.contains(static_cast<int>(v)))
            fail(fmt::format("class id {} is not in the class table", s));
        // 0 is "no user label" in the user_label grid, so it cannot be painted (erase removes labels).
        if (v == 0) fail("class 0 (background) cannot be painted; use erase to remove labels");
        return static_cast<int>(v);
    }

    double radius(size_t i) const
    {
        const double r = number(i, "radius");
        if (r <= 0) fail(fmt::format("radius must be positive, got {}", fields[i]));
        return r;
    }

    /// The x y z triples from field @a first to the end.
    std::vector<Eigen::Vector3d> points(size_t first) const
    {
        std::vector<Eigen::Vector3d> out;
        for (size_t i = first; i + 2 < fields.size(); i += 3) {
            const double x = number(i, "coordinate"), y = number(i + 1, "coordinate"), z = number(i + 2, "coordinate");
            out.emplace_back(x, y, z);
        }
        return out;
    }
};

/// "640x480" -> width, height (positive).
void parseSize(const Line& line, const std::string& text, Intrinsics& k)
{
    const size_t x = text.find('x');
    const auto positive = [&](const std::string& s) {
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (s.empty() || end == s.c_str() || *end != '\0' || v <= 0)
            line.fail(fmt::format("image size '{}' is not WIDTHxHEIGHT (e.g. 640x480)", text));
        if (v > kMaxEncloseImageSide)
            line.fail(fmt::format("image size '{}' is too large: at most {} pixels a side", text, kMaxEncloseImageSide));
        return static_cast<int>(v);
    };
    if (x == std::string::npos) line.fail(fmt::format("image size '{}' is not WIDTHxHEIGHT (e.g. 640x480)", text));
    k.width = positive(text.substr(0, x));
    k.height = positive(text.substr(x + 1));
}

Stroke parsePaint(const Line& line, const ClassTable& classes)
{
    const size_t n = line.fields.size();
    if (n < 6 || (n - 3) % 3 != 0) line.fail("paint needs <class-id> <radius> then x y z triples");
    Stroke s;
    s.kind = Stroke::Kind::Paint;
    s.classId = line.classId(1, classes);
    s.radius = line.radius(2);
    s.points = line.points(3);
    return s;
}

Stroke parseErase(const Line& line)
{
    const size_t n = line.fields.size();
    if (n < 5 || (n - 2) % 3 != 0) line.fail("erase needs <radius> then x y z triples");
    Stroke s;
    s.kind = Stroke::Kind::Erase;
    s.radius = line.radius(1);
    s.points = line.points(2);
    return s;
}

Stroke parseEnclose(const Line& line, const ClassTable& classes, const std::filesystem::path& baseDir)
{
    const size_t n = line.fields.size();
    if (n < 5 || (n - 5) % 2 != 0)
        line.fail("enclose needs <class-id> <pose-file> <fx,fy,cx,cy> <width>x<height> then u v pairs");
    if (n < 11) line.fail(fmt::format("enclose polygon needs at least 3 points, got {}", (n - 5) / 2));
    Stroke s;
    s.kind = Stroke::Kind::Enclose;
    s.classId = line.classId(1, classes);
    const std::filesystem::path pose = baseDir / line.fields[2]; // an absolute path replaces baseDir
    try {
        s.cameraToWorld = readPoseFile(pose);
    } catch (const InputError& e) {
        line.fail(e.what());
    }
    s.intrinsics = parseIntrinsics(line.fields[3], line.where + ": intrinsics");
    parseSize(line, line.fields[4], s.intrinsics);
    for (size_t i = 5; i + 1 < n; i += 2) {
        const double u = line.number(i, "pixel coordinate"), v = line.number(i + 1, "pixel coordinate");
        s.polygon.emplace_back(u, v);
    }
    return s;
}

Stroke parseSolve(const Line& line)
{
    if (line.fields.size() != 1) line.fail("solve takes no arguments");
    Stroke s;
    s.kind = Stroke::Kind::Solve;
    return s;
}

} // namespace

std::vector<Stroke> parseStrokes(std::istream& in, const std::string& source, const ClassTable& classes,
                                 const std::filesystem::path& baseDir)
{
    skipByteOrderMark(in);
    std::vector<Stroke> strokes;
    std::string text;
    for (int number = 1; std::getline(in, text); ++number) {
        if (const size_t hash = text.find('#'); hash != std::string::npos) text.erase(hash);
        Line line;
        std::istringstream fields(text);
        for (std::string f; fields >> f;) line.fields.push_back(f);
        if (line.fields.empty()) continue;
        line.where = fmt::format("{}:{}", source, number);
        const std::string& keyword = line.fields[0];
        Stroke s;
        if (keyword == "paint") s = parsePaint(line, classes);
        else if (keyword == "erase") s = parseErase(line);
        else if (keyword == "enclose") s = parseEnclose(line, classes, baseDir);
        else if (keyword == "solve") s = parseSolve(line);
        else line.fail(fmt::format("unknown stroke '{}' (known: paint, erase, enclose, solve)", keyword));
        s.line = number;
        s.source = source;
        strokes.push_back(std::move(s));
    }
    if (in.bad()) throw InputError(fmt::format("{}: read error", source));
    return strokes;
}

std::vector<Stroke> readStrokeFile(const std::filesystem::path& file, const ClassTable& classes)
{
    if (std::filesystem::is_directory(file)) throw InputError(fmt::format("{}: is a folder, expected a strokes file", file.string()));
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open strokes file", file.string()));
    return parseStrokes(in, file.string(), classes, file.parent_path());
}

std::string formatStroke(const Stroke& stroke)
{
    // fmt's "{}" is the shortest text that reads back as the same double.
    if (stroke.kind == Stroke::Kind::Solve) return "solve";
    std::string text;
    if (stroke.kind == Stroke::Kind::Paint) text = fmt::format("paint {} {}", stroke.classId, stroke.radius);
    else if (stroke.kind == Stroke::Kind::Erase) text = fmt::format("erase {}", stroke.radius);
    else throw InputError("formatStroke: enclose strokes refer to a pose file and cannot be formatted");
    for (const Eigen::Vector3d& p : stroke.points) text += fmt::format(" {} {} {}", p.x(), p.y(), p.z());
    return text;
}

} // namespace vdbpaint
