#include "vdbpaint/io/PlyFile.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vdbpaint {

namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Type> parseType(std::string_view s)
{
    if (s == "char" || s == "int8") return Type::Int8;
    if (s == "uchar" || s == "uint8") return Type::UInt8;
    if (s == "short" || s == "int16") return Type::Int16;
    if (s == "ushort" || s == "uint16") return Type::UInt16;
    if (s == "int" || s == "int32") return Type::Int32;
    if (s == "uint" || s == "uint32") return Type::UInt32;
    if (s == "float" || s == "float32") return Type::Float32;
    if (s == "double" || s == "float64") return Type::Float64;
    return std::nullopt;
}

size_t sizeOf(Type t)
{
    switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
    }
    return 1;
}

bool isInteger(Type t) { return t != Type::Float32 && t != Type::Float64; }

/// What a colour channel of this type is divided by to give 0..1.
double colorScale(Type t)
{
    switch (t) {
    case Type::Int8: return 127.0;
    case Type::UInt8: return 255.0;
    case Type::Int16: return 32767.0;
    case Type::UInt16: return 65535.0;
    case Type::Int32: return 2147483647.0;
    case Type::UInt32: return 4294967295.0;
    default: return 1.0;
    }
}

struct Property {
    std::string name;
    Type type = Type::Float32;   ///< the item type for a list
    bool isList = false;
    Type countType = Type::UInt8;
};

struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> properties;
};

enum class Format { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct Header {
    Format format = Format::Ascii;
    std::vector<Element> elements;
    size_t dataOffset = 0;
};

std::vector<std::string_view> splitWords(std::string_view line)
{
    std::vector<std::string_view> words;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        const size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) words.push_back(line.substr(start, i - start));
    }
    return words;
}

Header parseHeader(std::string_view bytes, const std::string& source)
{
    if (!(bytes.substr(0, 4) == "ply\n" || bytes.substr(0, 5) == "ply\r\n"))
        throw InputError(fmt::format("{}: not a PLY file (it does not start with a 'ply' line)", source));
    Header h;
    bool haveFormat = false;
    size_t pos = 0;
    for (int lineNo = 1;; ++lineNo) {
        const size_t eol = bytes.find('\n', pos);
        if (eol == std::string_view::npos)
            throw InputError(fmt::format("{}: bad header: the file ends before 'end_header'", source));
        std::string_view line = bytes.substr(pos, eol - pos);
        pos = eol + 1;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        const auto bad = [&](const std::string& why) {
            return InputError(fmt::format("{}: bad header line {}: {}", source, lineNo, why));
        };
        const std::vector<std::string_view> w = splitWords(line);
        if (lineNo == 1) continue; // "ply"
        if (w.empty()) throw bad("empty line");
        const std::string_view key = w[0];
        if (key == "comment" || key == "obj_info") continue;
        if (key == "end_header") {
            if (!haveFormat) throw bad("'end_header' before any 'format' line");
            h.dataOffset = pos;
            return h;
        }
        if (key == "format") {
            if (w.size() != 3) throw bad("expected 'format <encoding> 1.0'");
            if (w[1] == "ascii") h.format = Format::Ascii;
            else if (w[1] == "binary_little_endian") h.format = Format::BinaryLittleEndian;
            else if (w[1] == "binary_big_endian") h.format = Format::BinaryBigEndian;
            else throw InputError(fmt::format("{}: unsupported format '{}' (line {}; expected ascii, binary_little_endian "
                                              "or binary_big_endian)", source, w[1], lineNo));
            haveFormat = true;
        }
        else if (key == "element") {
            uint64_t count = 0;
            if (w.size() != 3) throw bad("expected 'element <name> <count>'");
            const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), count);
            if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size()) throw bad(fmt::format("bad count '{}'", w[2]));
            h.elements.push_back({std::string(w[1]), count, {}});
        }
        else if (key == "property") {
            if (h.elements.empty()) throw bad("property before any element");
            Property p;
            if (w.size() == 5 && w[1] == "list") {
                const auto countType = parseType(w[2]), itemType = parseType(w[3]);
                if (!countType || !isInteger(*countType)) throw bad(fmt::format("bad list count type '{}'", w[2]));
                if (!itemType) throw bad(fmt::format("unknown type '{}'", w[3]));
                p.isList = true;
                p.countType = *countType;
                p.type = *itemType;
                p.name = std::string(w[4]);
            }
            else if (w.size() == 3) {
                const auto type = parseType(w[1]);
                if (!type) throw bad(fmt::format("unknown type '{}'", w[1]));
                p.type = *type;
                p.name = std::string(w[2]);
            }
            else
                throw bad("expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
            h.elements.back().properties.push_back(p);
        }
        else
            throw bad(fmt::format("unknown keyword '{}'", key));
    }
}

enum class Read { Value, End, Bad };

/// Whitespace-separated numbers; line breaks carry no meaning (as in rply and Open3D).
class AsciiReader {
public:
    AsciiReader(const char* begin, const char* end) : mPos(begin), mEnd(end) {}
    /// The least number of bytes one value takes (a digit and a separator): bounds allocations.
    static constexpr size_t kMinBytes = 2;
    size_t minBytes(Type) const { return kMinBytes; }
    size_t remaining() const { return size_t(mEnd - mPos); }
    Read read(Type, double& value)
    {
        while (mPos < mEnd && (*mPos == ' ' || *mPos == '\t' || *mPos == '\r' || *mPos == '\n')) ++mPos;
        if (mPos == mEnd) return Read::End;
        const char* start = mPos;
        while (mPos < mEnd && !(*mPos == ' ' || *mPos == '\t' || *mPos == '\r' || *mPos == '\n')) ++mPos;
        const char* first = (*start == '+' && mPos - start > 1) ? start + 1 : start; // from_chars rejects '+'
        const auto r = std::from_chars(first, mPos, value);
        mToken = std::string_view(start, size_t(mPos - start));
        return r.ec == std::errc() && r.ptr == mPos ? Read::Value : Read::Bad;
    }
    bool skip(Type t, uint64_t n)
    {
        double v = 0;
        for (uint64_t i = 0; i < n; ++i)
            if (read(t, v) != Read::Value) return false;
        return true;
    }
    std::string badToken() const { return fmt::format("bad number '{}'", mToken.substr(0, 40)); }

private:
    const char* mPos;
    const char* mEnd;
    std::string_view mToken;
};

template <bool kSwap>
class BinaryReader {
public:
    BinaryReader(const char* begin, const char* end) : mPos(begin), mEnd(end) {}
    size_t minBytes(Type t) const { return sizeOf(t); }
    size_t remaining() const { return size_t(mEnd - mPos); }
    Read read(Type t, double& value)
    {
        const size_t n = sizeOf(t);
        if (remaining() < n) return Read::End;
        unsigned char b[8];
        std::memcpy(b, mPos, n);
        if constexpr (kSwap) std::reverse(b, b + n);
        mPos += n;
        switch (t) {
        case Type::Int8: value = static_cast<int8_t>(b[0]); break;
        case Type::UInt8: value = b[0]; break;
        case Type::Int16: value = load<int16_t>(b); break;
        case Type::UInt16: value = load<uint16_t>(b); break;
        case Type::Int32: value = load<int32_t>(b); break;
        case Type::UInt32: value = load<uint32_t>(b); break;
        case Type::Float32: value = load<float>(b); break;
        case Type::Float64: value = load<double>(b); break;
        }
        return Read::Value;
    }
    bool skip(Type t, uint64_t n)
    {
        if (n > remaining() / sizeOf(t)) return false;
        mPos += n * sizeOf(t);
        return true;
    }
    std::string badToken() const { return "bad value"; }

private:
    template <class T>
    static T load(const unsigned char* b)
    {
        T v;
        std::memcpy(&v, b, sizeof v);
        return v;
    }
    const char* mPos;
    const char* mEnd;
};

/// Reads one file's data section with one of the readers above.
template <class Reader>
class DataParser {
public:
    DataParser(Reader& in, const Header& h, const std::string& source) : mIn(in), mHeader(h), mSource(source) {}

    ScanData parse()
    {
        const Element* vertex = nullptr;
        for (const Element& e : mHeader.elements)
            if (e.name == "vertex" && !vertex) vertex = &e;
        if (!vertex) throw InputError(fmt::format("{}: no 'vertex' element", mSource));
        if (vertex->count > uint64_t(std::numeric_limits<int32_t>::max()))
            throw InputError(fmt::format("{}: {} vertices is more than this reader supports", mSource, vertex->count));
        mVertexCount = vertex->count;
        for (const Element& e : mHeader.elements) {
            if (&e == vertex) readVertices(e);
            else if (e.name == "face") readFaces(e);
            else skipElement(e);
        }
        return std::move(mScan);
    }

private:
    std::string plural(const Element& e) const
    {
        if (e.name == "vertex") return "vertices";
        if (e.name == "face") return "faces";
        return fmt::format("'{}' elements", e.name);
    }
    InputError truncated(const Element& e, uint64_t done) const
    {
        return InputError(
            fmt::format("{}: truncated data: expected {} {}, file ends after {}", mSource, e.count, plural(e), done));
    }
    InputError badValue(const Element& e, uint64_t i) const
    {
        return InputError(fmt::format("{}: {} in {} {}", mSource, mIn.badToken(), e.name, i));
    }
    /// How many records can fit in what is left of the file: caps reservations, so a header that
    /// claims billions of records cannot make us allocate before the data runs out.
    size_t fitting(const Element& e) const
    {
        size_t bytes = 0;
        for (const Property& p : e.properties) bytes += mIn.minBytes(p.isList ? p.countType : p.type);
        return size_t(std::min<uint64_t>(e.count, mIn.remaining() / std::max<size_t>(bytes, 1)));
    }
    /// Reads a list's length; false at the end of the data or when the rest cannot hold it.
    bool readListCount(const Property& p, const Element& e, uint64_t i, uint64_t& n)
    {
        double v = 0;
        const Read r = mIn.read(p.countType, v);
        if (r == Read::Bad) throw badValue(e, i);
        if (r == Read::End) return false;
        if (!(v >= 0 && v == std::floor(v)))
            throw InputError(fmt::format("{}: {} {}: bad list length {}", mSource, e.name, i, v));
        const uint64_t room = mIn.remaining() / mIn.minBytes(p.type);
        if (v > double(room)) return false;
        n = uint64_t(v);
        return true;
    }
    /// Reads or skips one property of record @a i; a scalar's value goes to @a value.
    bool readProperty(const Property& p, const Element& e, uint64_t i, double& value)
    {
        if (p.isList) {
            uint64_t n = 0;
            return readListCount(p, e, i, n) && mIn.skip(p.type, n);
        }
        const Read r = mIn.read(p.type, value);
        if (r == Read::Bad) throw badValue(e, i);
        return r == Read::Value;
    }

    void skipElement(const Element& e)
    {
        // Without properties an element holds no bytes, whatever its count (a count of 2e16 would
        // otherwise loop for days; found by FuzzPlyFile).
        if (e.properties.empty()) return;
        double v = 0;
        for (uint64_t i = 0; i < e.count; ++i)
            for (const Property& p : e.properties)
                if (!readProperty(p, e, i, v)) throw truncated(e, i);
    }

    enum Slot { X, Y, Z, NX, NY, NZ, Red, Green, Blue, Label, Instance, kSlots };

    void readVertices(const Element& e)
    {
        static const std::array<const char*, kSlots> names{"x",   "y",     "z",    "nx",    "ny",      "nz",
                                                            "red", "green", "blue", "label", "instance"};
        std::vector<int> slotOf(e.properties.size(), -1);
        std::array<bool, kSlots> has{};
        std::array<double, kSlots> scale{};
        for (size_t k = 0; k < e.properties.size(); ++k) {
            const Property& p = e.properties[k];
            for (int s = 0; s < kSlots; ++s)
                if (!p.isList && p.name == names[s] && !has[s]) {
                    slotOf[k] = s;
                    has[s] = true;
                    scale[s] = colorScale(p.type);
                }
        }
        if (!(has[X] && has[Y] && has[Z]))
            throw InputError(fmt::format("{}: element 'vertex' lacks one of the properties x, y, z", mSource));
        const bool normals = has[NX] && has[NY] && has[NZ];
        const bool colors = has[Red] && has[Green] && has[Blue];
        const size_t reserve = fitting(e);
        mScan.points.reserve(reserve);
        if (normals) mScan.normals.reserve(reserve);
        if (colors) mScan.colors.reserve(reserve);
        if (has[Label]) mScan.labels.reserve(reserve);
        if (has[Instance]) mScan.instances.reserve(reserve);

        const auto id = [](double v) {
            return std::isfinite(v) ? static_cast<int32_t>(std::clamp(std::round(v), -2147483648.0, 2147483647.0)) : 0;
        };
        std::array<double, kSlots> v{};
        for (uint64_t i = 0; i < e.count; ++i) {
            for (size_t k = 0; k < e.properties.size(); ++k) {
                double value = 0;
                if (!readProperty(e.properties[k], e, i, value)) throw truncated(e, i);
                if (slotOf[k] >= 0) v[size_t(slotOf[k])] = value;
            }
            const Eigen::Vector3f p(static_cast<float>(v[X]), static_cast<float>(v[Y]), static_cast<float>(v[Z]));
            if (!p.allFinite())
                throw InputError(
                    fmt::format("{}: non-finite coordinate at vertex {} ({}, {}, {})", mSource, i, v[X], v[Y], v[Z]));
            mScan.points.push_back(p);
            if (normals) mScan.normals.emplace_back(float(v[NX]), float(v[NY]), float(v[NZ]));
            if (colors) {
                Eigen::Vector3f c;
                for (int ch = 0; ch < 3; ++ch) {
                    const double x = v[size_t(Red + ch)] / scale[size_t(Red + ch)];
                    c[ch] = std::isfinite(x) ? float(std::clamp(x, 0.0, 1.0)) : 0.0f;
                }
                mScan.colors.push_back(c);
            }
            if (has[Label]) mScan.labels.push_back(id(v[Label]));
            if (has[Instance]) mScan.instances.push_back(id(v[Instance]));
        }
    }

    void readFaces(const Element& e)
    {
        int indexProperty = -1;
        for (size_t k = 0; k < e.properties.size(); ++k)
            if (e.properties[k].isList && (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index") &&
                indexProperty < 0)
                indexProperty = int(k);
        if (indexProperty < 0 && e.count > 0)
            throw InputError(fmt::format("{}: element 'face' has no list property 'vertex_indices'", mSource));
        mScan.triangles.reserve(fitting(e));
        std::vector<int32_t> polygon;
        double v = 0;
        for (uint64_t i = 0; i < e.count; ++i) {
            for (size_t k = 0; k < e.properties.size(); ++k) {
                const Property& p = e.properties[k];
                if (int(k) != indexProperty) {
                    if (!readProperty(p, e, i, v)) throw truncated(e, i);
                    continue;
                }
                uint64_t n = 0;
                if (!readListCount(p, e, i, n)) throw truncated(e, i);
                polygon.clear();
                for (uint64_t j = 0; j < n; ++j) {
                    const Read r = mIn.read(p.type, v);
                    if (r == Read::Bad) throw badValue(e, i);
                    if (r == Read::End) throw truncated(e, i);
                    if (!(v >= 0 && v < double(mVertexCount) && v == std::floor(v)))
                        throw InputError(fmt::format("{}: face {}: vertex index {} out of range (the file has {} vertices)",
                                                     mSource, i, v, mVertexCount));
                    polygon.push_back(int32_t(v));
                }
                for (size_t j = 1; j + 1 < polygon.size(); ++j) // a fan; polygons of < 3 vertices add nothing
                    mScan.triangles.emplace_back(polygon[0], polygon[j], polygon[j + 1]);
            }
        }
    }

    Reader& mIn;
    const Header& mHeader;
    const std::string& mSource;
    uint64_t mVertexCount = 0;
    ScanData mScan;
};

template <class Reader>
ScanData parseWith(const std::string& bytes, const Header& h, const std::string& source)
{
    Reader in(bytes.data() + h.dataOffset, bytes.data() + bytes.size());
    return DataParser<Reader>(in, h, source).parse();
}

std::string readBytes(const std::filesystem::path& file)
{
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec))
        throw InputError(fmt::format("{}: is a folder, expected a .ply file", file.string()));
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw InputError(
            fmt::format("{}: {}", file.string(), std::filesystem::exists(file, ec) ? "cannot be read" : "no such file"));
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(fmt::format("{}: read error", file.string()));
    return bytes;
}

} // namespace

ScanData readPly(const std::filesystem::path& file)
{
    const std::string source = file.string();
    const std::string bytes = readBytes(file);
    const Header h = parseHeader(bytes, source);
    constexpr bool kLittleHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
    switch (h.format) {
    case Format::Ascii: return parseWith<AsciiReader>(bytes, h, source);
    case Format::BinaryLittleEndian: return parseWith<BinaryReader<!kLittleHost>>(bytes, h, source);
    case Format::BinaryBigEndian: return parseWith<BinaryReader<kLittleHost>>(bytes, h, source);
    }
    return {};
}


namespace {

void writePlyHeader(std::ostream& out, const TriangleMesh& mesh, bool hasColor, bool hasLabel, std::string_view creator)
{
    out << "ply\nformat binary_little_endian 1.0\n";
    if (!creator.empty()) out << "comment creator " << creator << "\n";
    out << "element vertex " << mesh.points.size() << "\n";
    out << "property float x\nproperty float y\nproperty float z\n";
    if (hasColor) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (hasLabel) out << "property int label\nproperty float scalar_label\n";
    out << "element face " << mesh.triangles.size() << "\n";
    out << "property list uchar int vertex_indices\nend_header\n";
}

void writePlyVertices(std::ostream& out, const TriangleMesh& mesh, bool hasColor, bool hasLabel)
{
    const size_t vertexBytes = 12 + (hasColor ? 3 : 0) + (hasLabel ? 8 : 0);
    std::vector<char> buf(vertexBytes * mesh.points.size());
    char* p = buf.data();
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        std::memcpy(p, mesh.points[i].asPointer(), 12);
        p += 12;
        if (hasColor) {
            std::memcpy(p, mesh.colors[i].data(), 3);
            p += 3;
        }
        if (hasLabel) {
            const int32_t label = mesh.labels[i];
            const float scalar = static_cast<float>(label);
            std::memcpy(p, &label, 4);
            std::memcpy(p + 4, &scalar, 4);
            p += 8;
        }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void writePlyFaces(std::ostream& out, const TriangleMesh& mesh)
{
    std::vector<char> buf(13 * mesh.triangles.size());
    char* p = buf.data();
    for (const openvdb::Vec3I& t : mesh.triangles) {
        *p++ = 3;
        const int32_t idx[3] = {static_cast<int32_t>(t[0]), static_cast<int32_t>(t[1]), static_cast<int32_t>(t[2])};
        std::memcpy(p, idx, 12);
        p += 12;
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

} // namespace

void writePly(const std::filesystem::path& file, const TriangleMesh& mesh, std::string_view creator)
{
    static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the PLY writer writes the host's bytes as little-endian");
    const bool hasColor = mesh.colors.size() == mesh.points.size() && !mesh.points.empty();
    const bool hasLabel = mesh.labels.size() == mesh.points.size() && !mesh.points.empty();
    writeFileAtomically(file, [&](std::ostream& out) {
        writePlyHeader(out, mesh, hasColor, hasLabel, creator);
        writePlyVertices(out, mesh, hasColor, hasLabel);
        writePlyFaces(out, mesh);
    });
}

} // namespace vdbpaint
