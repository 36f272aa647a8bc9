#include "vdbpaint/label/StrokeFile.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"

#include <fmt/format.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

namespace vdbpaint {

namespace {

/// One line of a strokes file split into fields, with its location for messages.
struct Line {
    std::vector<std::string> fields;
    std::string where; ///< "<source>:<line>"
    std::filesystem::path baseDir;

    [[noreturn]] void fail(const std::string& problem) const { throw InputError(fmt::format("{}: {}", where, problem)); }

    double number(size_t i, const char* what) const
    {
        const std::string& s = fields[i];
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end != '\0' || !std::isfinite(v)) fail(fmt::format("{} '{}' is not a finite number", what, s));
        return v;
    }

    long integer(size_t i, const char* what, long lo, long hi) const
    {
        const std::string& s = fields[i];
        char* end = nullptr;
        errno = 0;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (end == s.c_str() || *end != '\0' || errno == ERANGE) fail(fmt::format("{} '{}' is not an integer", what, s));
        if (v < lo || v > hi) fail(fmt::format("{} {} is out of range ({} to {})", what, s, lo, hi));
        return v;
    }

    /// A class id of @a classes; 0 ("no user label") only with @a zeroAllowed.
    int classId(size_t i, const ClassTable& classes, bool zeroAllowed = false) const
    {
        const std::string& s = fields[i];
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (end == s.c_str() || *end != '\0') fail(fmt::format("class id '{}' is not an integer", s));
        if (v < 0 || v > ClassTable::kMaxId || !classes.contains(static_cast<int>(v)))
            fail(fmt::format("class id {} is not in the class table", s));
        // 0 is "no user label" in the user_label grid, so it cannot be painted (erase removes labels).
        if (v == 0 && !zeroAllowed) fail("class 0 (background) cannot be painted; use erase to remove labels");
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

    void expectFields(size_t n, const char* usage) const
    {
        if (fields.size() != n) fail(usage);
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

/// A pose field: 12 comma-separated numbers (3x4 camera-to-world, row-major), else a pose file
/// (relative to the strokes file's folder; an absolute path replaces it).
Pose parsePose(const Line& line, const std::string& text)
{
    if (text.find(',') == std::string::npos) {
        try {
            return readPoseFile(line.baseDir / text);
        } catch (const InputError& e) {
            line.fail(e.what());
        }
    }
    Line numbers{{}, line.where, {}};
    std::istringstream in(text);
    for (std::string s; std::getline(in, s, ',');) numbers.fields.push_back(s);
    if (numbers.fields.size() != 12)
        line.fail(fmt::format("an inline pose has 12 comma-separated numbers (3x4, row-major), got {}", numbers.fields.size()));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (size_t i = 0; i < 12; ++i) m(int(i / 4), int(i % 4)) = numbers.number(i, "pose value");
    return toRigidPose(m, line.where);
}

/// The camera of an enclose or drag line: pose, intrinsics and image size from field @a first on.
void parseCamera(const Line& line, size_t first, Stroke& s)
{
    s.cameraToWorld = parsePose(line, line.fields[first]);
    s.intrinsics = parseIntrinsics(line.fields[first + 1], line.where + ": intrinsics");
    parseSize(line, line.fields[first + 2], s.intrinsics);
}

using Parser = std::function<void(const Line&, ClassTable&, Stroke&)>;

void parsePaint(const Line& line, ClassTable& classes, Stroke& s)
{
    const size_t n = line.fields.size();
    if (n < 6 || (n - 3) % 3 != 0) line.fail("paint needs <class-id> <radius> then x y z triples");
    s.classId = line.classId(1, classes);
    s.radius = line.radius(2);
    s.points = line.points(3);
}

void parseErase(const Line& line, ClassTable&, Stroke& s)
{
    const size_t n = line.fields.size();
    if (n < 5 || (n - 2) % 3 != 0) line.fail("erase needs <radius> then x y z triples");
    s.radius = line.radius(1);
    s.points = line.points(2);
}

void parseEnclose(const Line& line, ClassTable& classes, Stroke& s)
{
    const size_t n = line.fields.size();
    if (n < 5 || (n - 5) % 2 != 0)
        line.fail("enclose needs <class-id> <pose-file> <fx,fy,cx,cy> <width>x<height> then u v pairs");
    if (n < 11) line.fail(fmt::format("enclose polygon needs at least 3 points, got {}", (n - 5) / 2));
    s.classId = line.classId(1, classes);
    parseCamera(line, 2, s);
    for (size_t i = 5; i + 1 < n; i += 2) {
        const double u = line.number(i, "pixel coordinate"), v = line.number(i + 1, "pixel coordinate");
        s.polygon.emplace_back(u, v);
    }
}

void parseDrag(const Line& line, ClassTable&, Stroke& s)
{
    line.expectFields(6, "drag needs <pose> <fx,fy,cx,cy> <width>x<height> <near> <far>");
    parseCamera(line, 1, s);
    s.nearDepth = line.number(4, "near depth");
    s.farDepth = line.number(5, "far depth");
    if (!(s.nearDepth >= 0 && s.farDepth > s.nearDepth)) line.fail("drag needs 0 <= near < far");
}

void parseSegments(const Line& line, ClassTable& classes, Stroke& s)
{
    if (line.fields.size() < 3) line.fail("segments needs <class-id> then segment ids");
    s.classId = line.classId(1, classes);
    for (size_t i = 2; i < line.fields.size(); ++i) s.segments.push_back(int32_t(line.integer(i, "segment id", 1, INT32_MAX)));
}

void parseLabels(const Line& line, ClassTable& classes, Stroke& s)
{
    const size_t n = line.fields.size();
    if (n < 5 || (n - 1) % 4 != 0) line.fail("labels needs i j k <class-id> quadruples");
    for (size_t i = 1; i + 3 < n; i += 4) {
        Stroke::VoxelLabel v;
        for (int axis = 0; axis < 3; ++axis) v.ijk[size_t(axis)] = int(line.integer(i + size_t(axis), "voxel index", INT32_MIN, INT32_MAX));
        v.label = line.classId(i + 3, classes, true);
        s.labels.push_back(v);
    }
}

void parseAddClass(const Line& line, ClassTable& classes, Stroke& s)
{
    line.expectFields(6, "class needs <id> <name> <r> <g> <b>");
    s.classId = int(line.integer(1, "class id", 1, ClassTable::kMaxId));
    s.text = line.fields[2];
    for (size_t c = 0; c < 3; ++c) s.color[c] = uint8_t(line.integer(3 + c, "colour", 0, 255));
    if (const ClassInfo* known = classes.find(s.classId)) {
        if (known->name != s.text) line.fail(fmt::format("class {} is '{}' in the class table, not '{}'", s.classId, known->name, s.text));
        return;
    }
    classes.insert(ClassInfo{s.classId, s.text, s.color}, line.where);
}

/// What follows a keyword: nothing, one word (mode) or the rest of the line (open, save: a file).
enum class Words { None, One, Rest };

Parser wordsAfter(Words words, const char* usage)
{
    return [words, usage](const Line& line, ClassTable&, Stroke& s) {
        const size_t n = line.fields.size();
        if ((words == Words::None && n != 1) || (words == Words::One && n != 2) || (words == Words::Rest && n < 2)) line.fail(usage);
        for (size_t i = 1; i < n; ++i) s.text += (i > 1 ? " " : "") + line.fields[i];
    };
}

const std::map<std::string, std::pair<Stroke::Kind, Parser>>& parsers()
{
    using K = Stroke::Kind;
    static const std::map<std::string, std::pair<K, Parser>> table = {
        {"paint", {K::Paint, parsePaint}},
        {"erase", {K::Erase, parseErase}},
        {"enclose", {K::Enclose, parseEnclose}},
        {"solve", {K::Solve, wordsAfter(Words::None, "solve takes no arguments")}},
        {"drag", {K::Drag, parseDrag}},
        {"segments", {K::Segments, parseSegments}},
        {"labels", {K::Labels, parseLabels}},
        {"undo", {K::Undo, wordsAfter(Words::None, "undo takes no arguments")}},
        {"redo", {K::Redo, wordsAfter(Words::None, "redo takes no arguments")}},
        {"class", {K::AddClass, parseAddClass}},
        {"mode", {K::Mode, wordsAfter(Words::One, "mode needs one word")}},
        {"open", {K::Open, wordsAfter(Words::Rest, "open needs a file")}},
        {"save", {K::Save, wordsAfter(Words::Rest, "save needs a file")}},
        {"quit", {K::Quit, wordsAfter(Words::None, "quit takes no arguments")}},
    };
    return table;
}

/// Splits off a leading `@<seconds>` field into @a s.time.
void takeTime(Line& line, Stroke& s)
{
    if (line.fields.empty() || line.fields[0].empty() || line.fields[0][0] != '@') return;
    line.fields[0].erase(0, 1);
    s.time = line.number(0, "time");
    if (s.time < 0) line.fail(fmt::format("time must not be negative, got {}", s.time));
    line.fields.erase(line.fields.begin());
    if (line.fields.empty()) line.fail("a time needs an event after it");
}

Stroke parseLine(Line& line, ClassTable& classes)
{
    Stroke s;
    takeTime(line, s);
    const auto it = parsers().find(line.fields[0]);
    if (it == parsers().end())
        line.fail(fmt::format("unknown stroke '{}' (known: paint, erase, enclose, solve; in session logs also drag, segments, "
                              "labels, undo, redo, class, mode, open, save, quit)",
                              line.fields[0]));
    s.kind = it->second.first;
    it->second.second(line, classes, s);
    return s;
}

} // namespace

StrokeLines parseStrokeLines(std::istream& in, const std::string& source, const ClassTable& classes,
                             const std::filesystem::path& baseDir)
{
    skipByteOrderMark(in);
    StrokeLines out{{}, classes, {}};
    bool sessionLog = false;
    std::string text;
    for (int number = 1; std::getline(in, text); ++number) {
        if (number == 1) sessionLog = text.rfind(kSessionLogHeader, 0) == 0;
        const bool cut = sessionLog && in.eof() && !text.empty(); // no end of line: the write was cut short
        if (const size_t hash = text.find('#'); hash != std::string::npos) text.erase(hash);
        Line line{{}, fmt::format("{}:{}", source, number), baseDir};
        std::istringstream fields(text);
        for (std::string f; fields >> f;) line.fields.push_back(f);
        if (line.fields.empty()) continue;
        try {
            if (cut) line.fail("the line is incomplete (no end of line: its writing was cut short)");
            Stroke s = parseLine(line, out.classes);
            s.line = number;
            s.source = source;
            out.strokes.push_back(std::move(s));
        } catch (const InputError& e) {
            out.error = e.what();
            return out;
        }
    }
    if (in.bad()) throw InputError(fmt::format("{}: read error", source));
    return out;
}

StrokeLines readStrokeLines(const std::filesystem::path& file, const ClassTable& classes)
{
    if (std::filesystem::is_directory(file)) throw InputError(fmt::format("{}: is a folder, expected a strokes file", file.string()));
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open strokes file", file.string()));
    return parseStrokeLines(in, file.string(), classes, file.parent_path());
}

std::vector<Stroke> parseStrokes(std::istream& in, const std::string& source, const ClassTable& classes,
                                 const std::filesystem::path& baseDir)
{
    StrokeLines lines = parseStrokeLines(in, source, classes, baseDir);
    if (!lines.error.empty()) throw InputError(lines.error);
    return std::move(lines.strokes);
}

std::vector<Stroke> readStrokeFile(const std::filesystem::path& file, const ClassTable& classes)
{
    StrokeLines lines = readStrokeLines(file, classes);
    if (!lines.error.empty()) throw InputError(lines.error);
    return std::move(lines.strokes);
}

namespace {

/// The pose inline (12 numbers), the intrinsics and the image size of an enclose or drag line.
std::string formatCamera(const Stroke& s)
{
    const Eigen::Matrix4d m = s.cameraToWorld.matrix();
    std::string pose;
    for (int i = 0; i < 12; ++i) pose += fmt::format("{}{}", i ? "," : "", m(i / 4, i % 4));
    const Intrinsics& k = s.intrinsics;
    return fmt::format("{} {},{},{},{} {}x{}", pose, k.fx, k.fy, k.cx, k.cy, k.width, k.height);
}

template <typename T>
std::string joined(const std::vector<T>& values, const std::function<std::string(const T&)>& format)
{
    std::string text;
    for (const T& v : values) text += " " + format(v);
    return text;
}

} // namespace

std::string formatStroke(const Stroke& s)
{
    // fmt's "{}" is the shortest text that reads back as the same double.
    const auto point = [](const Eigen::Vector3d& p) { return fmt::format("{} {} {}", p.x(), p.y(), p.z()); };
    using K = Stroke::Kind;
    switch (s.kind) {
    case K::Paint: return fmt::format("paint {} {}", s.classId, s.radius) + joined<Eigen::Vector3d>(s.points, point);
    case K::Erase: return fmt::format("erase {}", s.radius) + joined<Eigen::Vector3d>(s.points, point);
    case K::Enclose:
        return fmt::format("enclose {} {}", s.classId, formatCamera(s)) +
               joined<Eigen::Vector2d>(s.polygon, [](const Eigen::Vector2d& p) { return fmt::format("{} {}", p.x(), p.y()); });
    case K::Solve: return "solve";
    case K::Drag: return fmt::format("drag {} {} {}", formatCamera(s), s.nearDepth, s.farDepth);
    case K::Segments:
        return fmt::format("segments {}", s.classId) + joined<int32_t>(s.segments, [](const int32_t& id) { return std::to_string(id); });
    case K::Labels:
        return "labels" + joined<Stroke::VoxelLabel>(s.labels, [](const Stroke::VoxelLabel& v) {
                   return fmt::format("{} {} {} {}", v.ijk[0], v.ijk[1], v.ijk[2], v.label);
               });
    case K::Undo: return "undo";
    case K::Redo: return "redo";
    case K::AddClass: return fmt::format("class {} {} {} {} {}", s.classId, s.text, s.color[0], s.color[1], s.color[2]);
    case K::Mode: return "mode " + s.text;
    case K::Open: return "open " + s.text;
    case K::Save: return "save " + s.text;
    case K::Quit: return "quit";
    }
    return {};
}

} // namespace vdbpaint
