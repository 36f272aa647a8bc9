// readPly: the three encodings, every scalar type, meshes, skipped elements, and damaged files.
#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/export/Surface.h"
#include "vdbpaint/io/PlyFile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A property of a PLY written by the tests: a scalar, or a list when countType is set.
struct Prop {
    std::string type;
    std::string name;
    std::string countType;
};

/// An element with its records: per record, one value list per property (one value for a scalar).
struct Elem {
    std::string name;
    std::vector<Prop> props;
    std::vector<std::vector<std::vector<double>>> rows;
};

void putBinary(std::string& out, const std::string& type, double v, bool bigEndian)
{
    unsigned char b[8];
    size_t n = 0;
    const auto put = [&](auto x) {
        n = sizeof x;
        std::memcpy(b, &x, n);
    };
    if (type == "char" || type == "int8") put(int8_t(v));
    else if (type == "uchar" || type == "uint8") put(uint8_t(v));
    else if (type == "short" || type == "int16") put(int16_t(v));
    else if (type == "ushort" || type == "uint16") put(uint16_t(v));
    else if (type == "int" || type == "int32") put(int32_t(v));
    else if (type == "uint" || type == "uint32") put(uint32_t(v));
    else if (type == "float" || type == "float32") put(float(v));
    else if (type == "double" || type == "float64") put(double(v));
    else ADD_FAILURE() << "test writer: unknown type " << type;
    if (bigEndian) std::reverse(b, b + n);
    out.append(reinterpret_cast<const char*>(b), n);
}

/// A PLY file's bytes in @a format ("ascii", "binary_little_endian", "binary_big_endian").
std::string encodePly(const std::string& format, const std::vector<Elem>& elems)
{
    std::ostringstream header;
    header << "ply\nformat " << format << " 1.0\ncomment written by TestPlyFile\n";
    for (const Elem& e : elems) {
        header << "element " << e.name << " " << e.rows.size() << "\n";
        for (const Prop& p : e.props) {
            if (p.countType.empty()) header << "property " << p.type << " " << p.name << "\n";
            else header << "property list " << p.countType << " " << p.type << " " << p.name << "\n";
        }
    }
    header << "end_header\n";
    std::string out = header.str();
    const bool big = format == "binary_big_endian";
    for (const Elem& e : elems)
        for (const auto& row : e.rows) {
            std::ostringstream line;
            line.precision(9);
            for (size_t k = 0; k < e.props.size(); ++k) {
                const Prop& p = e.props[k];
                if (format == "ascii") {
                    if (!p.countType.empty()) line << row[k].size() << " ";
                    for (double v : row[k]) line << v << " ";
                }
                else {
                    if (!p.countType.empty()) putBinary(out, p.countType, double(row[k].size()), big);
                    for (double v : row[k]) putBinary(out, p.type, v, big);
                }
            }
            if (format == "ascii") out += line.str() + "\n";
        }
    return out;
}

void writeBytes(const fs::path& file, const std::string& bytes) { std::ofstream(file, std::ios::binary) << bytes; }

/// Four coloured, labelled points with normals, a skipped scalar and list property among them and
/// skipped elements before and after the vertices.
std::vector<Elem> smallCloud()
{
    Elem before{"material", {{"float", "shininess", ""}, {"uchar", "name", "uchar"}}, {{{0.5}, {65, 66}}, {{0.25}, {}}}};
    Elem vertex{"vertex",
                {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}, {"double", "confidence", ""},
                 {"float", "nx", ""}, {"float", "ny", ""}, {"float", "nz", ""}, {"uchar", "red", ""},
                 {"uchar", "green", ""}, {"uchar", "blue", ""}, {"int", "tags", "uchar"}, {"ushort", "label", ""},
                 {"int", "instance", ""}},
                {}};
    for (int i = 0; i < 4; ++i)
        vertex.rows.push_back({{0.25 * i}, {-1.5 + i}, {2.0 + 0.125 * i}, {0.9}, {0}, {0}, {1}, {double(60 * i)},
                               {255}, {0}, std::vector<double>(size_t(i), 7.0), {double(i % 3)}, {double(10 + i)}});
    Elem after{"edge", {{"int", "vertex1", ""}, {"int", "vertex2", ""}}, {{{0}, {1}}, {{2}, {3}}}};
    return {before, vertex, after};
}

void expectSmallCloud(const ScanData& s)
{
    ASSERT_EQ(s.points.size(), 4u);
    ASSERT_EQ(s.normals.size(), 4u);
    ASSERT_EQ(s.colors.size(), 4u);
    ASSERT_EQ(s.labels.size(), 4u);
    ASSERT_EQ(s.instances.size(), 4u);
    EXPECT_TRUE(s.triangles.empty());
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(s.points[size_t(i)], Eigen::Vector3f(0.25f * float(i), -1.5f + float(i), 2.0f + 0.125f * float(i))) << i;
        EXPECT_EQ(s.normals[size_t(i)], Eigen::Vector3f(0, 0, 1));
        EXPECT_FLOAT_EQ(s.colors[size_t(i)].x(), float(60 * i) / 255.0f);
        EXPECT_FLOAT_EQ(s.colors[size_t(i)].y(), 1.0f);
        EXPECT_FLOAT_EQ(s.colors[size_t(i)].z(), 0.0f);
        EXPECT_EQ(s.labels[size_t(i)], i % 3);
        EXPECT_EQ(s.instances[size_t(i)], 10 + i);
    }
}

template <class F>
std::string inputErrorOf(F&& f)
{
    return messageOf<InputError>(std::forward<F>(f));
}

} // namespace

TEST(PlyFile, SameCloudReadsIdenticallyInAllThreeEncodings)
{
    TempDir tmp;
    for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        SCOPED_TRACE(format);
        const fs::path file = tmp.path / (std::string(format) + ".ply");
        writeBytes(file, encodePly(format, smallCloud()));
        expectSmallCloud(readPly(file));
    }
}

TEST(PlyFile, ReadsEveryScalarTypeAndAlias)
{
    TempDir tmp;
    const std::vector<std::string> types{"char", "uchar", "short", "ushort", "int", "uint", "float", "double",
                                         "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
    for (const std::string& type : types)
        for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
            SCOPED_TRACE(type + " " + format);
            Elem v{"vertex", {{type, "x", ""}, {"float", "y", ""}, {type, "z", ""}, {type, "label", ""}}, {{{3}, {-1}, {100}, {7}}}};
            const fs::path file = tmp.path / "t.ply";
            writeBytes(file, encodePly(format, {v}));
            const ScanData s = readPly(file);
            ASSERT_EQ(s.points.size(), 1u);
            EXPECT_EQ(s.points[0], Eigen::Vector3f(3, -1, 100));
            ASSERT_EQ(s.labels.size(), 1u);
            EXPECT_EQ(s.labels[0], 7);
            EXPECT_TRUE(s.normals.empty());
            EXPECT_TRUE(s.colors.empty());
        }
}

TEST(PlyFile, FloatColoursAreZeroToOneAndUshortColoursAreScaled)
{
    TempDir tmp;
    Elem f{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}, {"float", "red", ""}, {"float", "green", ""},
                      {"float", "blue", ""}}, {{{0}, {0}, {0}, {0.25}, {1.5}, {-1}}}};
    writeBytes(tmp.path / "f.ply", encodePly("binary_little_endian", {f}));
    ScanData s = readPly(tmp.path / "f.ply");
    ASSERT_EQ(s.colors.size(), 1u);
    EXPECT_EQ(s.colors[0], Eigen::Vector3f(0.25f, 1.0f, 0.0f)) << "clamped to 0..1";
    Elem u{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}, {"ushort", "red", ""}, {"ushort", "green", ""},
                      {"ushort", "blue", ""}}, {{{0}, {0}, {0}, {65535}, {0}, {32768}}}};
    writeBytes(tmp.path / "u.ply", encodePly("ascii", {u}));
    s = readPly(tmp.path / "u.ply");
    ASSERT_EQ(s.colors.size(), 1u);
    EXPECT_NEAR(s.colors[0].x(), 1.0f, 1e-6);
    EXPECT_NEAR(s.colors[0].z(), 0.5f, 1e-4);
}

TEST(PlyFile, MeshFacesAreTriangulatedAsFans)
{
    TempDir tmp;
    Elem v{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}}, {}};
    for (int i = 0; i < 6; ++i) v.rows.push_back({{double(i)}, {double(i * i)}, {0}});
    Elem faces{"face", {{"uchar", "flags", ""}, {"int", "vertex_indices", "uchar"}, {"float", "texcoord", "uchar"}},
               {{{1}, {0, 1, 2}, {0.5, 0.5}}, {{2}, {2, 3, 4, 5}, {}}, {{3}, {0, 5}, {}}, {{4}, {5, 4, 3, 2, 1}, {1}}}};
    for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        SCOPED_TRACE(format);
        writeBytes(tmp.path / "m.ply", encodePly(format, {v, faces}));
        const ScanData s = readPly(tmp.path / "m.ply");
        EXPECT_EQ(s.points.size(), 6u);
        const std::vector<Eigen::Vector3i> expected{{0, 1, 2}, {2, 3, 4}, {2, 4, 5}, {5, 4, 3}, {5, 3, 2}, {5, 2, 1}};
        ASSERT_EQ(s.triangles.size(), expected.size()) << "the 2-vertex face adds nothing";
        for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(s.triangles[i], expected[i]) << i;
    }
    // "vertex_index" (the other common name) and a uint list count
    Elem faces2{"face", {{"uint", "vertex_index", "uint"}}, {{{3, 4, 5}}}};
    writeBytes(tmp.path / "m2.ply", encodePly("binary_big_endian", {v, faces2}));
    const ScanData s = readPly(tmp.path / "m2.ply");
    ASSERT_EQ(s.triangles.size(), 1u);
    EXPECT_EQ(s.triangles[0], Eigen::Vector3i(3, 4, 5));
}

TEST(PlyFile, ReadsTheProjectsOwnMeshOutput)
{
    TempDir tmp;
    TriangleMesh mesh;
    mesh.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
    mesh.triangles = {{0, 1, 2}, {1, 3, 2}};
    mesh.colors = {{{255, 0, 0}}, {{0, 255, 0}}, {{0, 0, 255}}, {{51, 102, 153}}};
    mesh.labels = {0, 3, 3, 12};
    writePly(tmp.path / "mesh.ply", mesh);
    const ScanData s = readPly(tmp.path / "mesh.ply");
    ASSERT_EQ(s.points.size(), 4u);
    EXPECT_EQ(s.points[3], Eigen::Vector3f(1, 1, 0.5f));
    ASSERT_EQ(s.triangles.size(), 2u);
    EXPECT_EQ(s.triangles[1], Eigen::Vector3i(1, 3, 2));
    ASSERT_EQ(s.colors.size(), 4u);
    EXPECT_FLOAT_EQ(s.colors[3].y(), 0.4f);
    EXPECT_EQ(s.labels, (std::vector<int32_t>{0, 3, 3, 12}));
}

TEST(PlyFile, CrlfHeaderAndEmptyCloud)
{
    TempDir tmp;
    writeBytes(tmp.path / "crlf.ply", "ply\r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\nproperty float y\r\n"
                                      "property float z\r\nend_header\r\n1 2 3\r\n");
    EXPECT_EQ(readPly(tmp.path / "crlf.ply").points.at(0), Eigen::Vector3f(1, 2, 3));
    writeBytes(tmp.path / "empty.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                                       "property float y\nproperty float z\nend_header\n");
    EXPECT_TRUE(readPly(tmp.path / "empty.ply").points.empty());
}

TEST(PlyFile, DamagedFilesGiveInputErrorsNamingTheFile)
{
    TempDir tmp;
    const auto errorOf = [&](const std::string& name, const std::string& bytes) {
        writeBytes(tmp.path / name, bytes);
        const std::string msg = inputErrorOf([&] { readPly(tmp.path / name); });
        EXPECT_TRUE(contains(msg, name)) << msg;
        return msg;
    };
    const std::string xyz = "property float x\nproperty float y\nproperty float z\n";

    EXPECT_TRUE(contains(inputErrorOf([&] { readPly(tmp.path / "missing.ply"); }), "missing.ply"));
    EXPECT_TRUE(contains(errorOf("text.ply", "hello, this is not a scan\n"), "not a PLY"));
    EXPECT_TRUE(contains(errorOf("noheaderend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"), "end_header"));
    std::string msg = errorOf("badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty floot x\nend_header\n1\n");
    EXPECT_TRUE(contains(msg, "line 4")) << msg;
    EXPECT_TRUE(contains(msg, "floot")) << msg;
    msg = errorOf("badcount.ply", "ply\nformat ascii 1.0\nelement vertex -3\n" + xyz + "end_header\n");
    EXPECT_TRUE(contains(msg, "line 3")) << msg;
    msg = errorOf("orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
    EXPECT_TRUE(contains(msg, "line 3")) << msg;
    msg = errorOf("format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + xyz + "end_header\n");
    EXPECT_TRUE(contains(msg, "unsupported format")) << msg;
    EXPECT_TRUE(contains(errorOf("noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n"), "x, y, z"));
    EXPECT_TRUE(contains(errorOf("novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n"), "vertex"));

    msg = errorOf("nan.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + "end_header\n0 0 0\n1 nan 1\n2 2 2\n");
    EXPECT_TRUE(contains(msg, "non-finite coordinate at vertex 1")) << msg;
    msg = errorOf("word.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n0 0 0\n1 one 1\n");
    EXPECT_TRUE(contains(msg, "'one'")) << msg;

    Elem v{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}}, {}};
    for (int i = 0; i < 4; ++i) v.rows.push_back({{double(i)}, {0}, {0}});
    for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        SCOPED_TRACE(format);
        const std::string full = encodePly(format, {v});
        const size_t cut = std::string(format) == "ascii" ? full.size() - 11 : full.size() - 16;
        msg = errorOf(std::string("cut-") + format + ".ply", full.substr(0, cut));
        EXPECT_TRUE(contains(msg, "expected 4 vertices, file ends after 2")) << msg;
        Elem f{"face", {{"int", "vertex_indices", "uchar"}}, {{{0, 1, 2}}, {{1, 2, 4}}}};
        msg = errorOf(std::string("range-") + format + ".ply", encodePly(format, {v, f}));
        EXPECT_TRUE(contains(msg, "face 1")) << msg;
        EXPECT_TRUE(contains(msg, "out of range")) << msg;
        Elem neg{"face", {{"int", "vertex_indices", "uchar"}}, {{{0, -1, 2}}}};
        EXPECT_TRUE(contains(errorOf(std::string("negative-") + format + ".ply", encodePly(format, {v, neg})), "out of range"));
        const std::string faces = encodePly(format, {v, f});
        msg = errorOf(std::string("cutface-") + format + ".ply", faces.substr(0, faces.size() - 3));
        EXPECT_TRUE(contains(msg, "expected 2 faces, file ends after 1")) << msg;
    }
}

// A header claiming billions of records must fail on the data, not on an allocation.
TEST(PlyFile, HugeCountsFailWithoutAllocating)
{
    TempDir tmp;
    const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
                             "property float y\nproperty float z\n";
    writeBytes(tmp.path / "huge.ply", head + "end_header\n" + std::string(120, '\0'));
    std::string msg = messageOf<InputError>([&] { readPly(tmp.path / "huge.ply"); });
    EXPECT_TRUE(contains(msg, "expected 2000000000 vertices, file ends after 10")) << msg;
    writeBytes(tmp.path / "hugelist.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                          "property float y\nproperty float z\nelement face 1\n"
                                          "property list uint int vertex_indices\nend_header\n" +
                                              std::string(36, '\0') + std::string("\xff\xff\xff\x7f", 4) + std::string(12, '\0'));
    msg = messageOf<InputError>([&] { readPly(tmp.path / "hugelist.ply"); });
    EXPECT_TRUE(contains(msg, "expected 1 faces, file ends after 0")) << msg;
    writeBytes(tmp.path / "toomany.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999999\n" + std::string("property float x\n"
                                         "property float y\nproperty float z\nend_header\n1 2 3\n"));
    EXPECT_TRUE(contains(messageOf<InputError>([&] { readPly(tmp.path / "toomany.ply"); }), "toomany.ply"));
}

// Random damage to a valid mesh never crashes: it reads, or fails with an InputError.
TEST(PlyFile, RandomlyDamagedFilesNeverCrash)
{
    TempDir tmp;
    Elem v{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}, {"uchar", "red", ""}, {"uchar", "green", ""},
                      {"uchar", "blue", ""}, {"ushort", "label", ""}}, {}};
    for (int i = 0; i < 20; ++i) v.rows.push_back({{double(i)}, {double(i % 3)}, {1}, {10}, {20}, {30}, {double(i % 4)}});
    Elem f{"face", {{"int", "vertex_indices", "uchar"}}, {}};
    for (int i = 0; i + 2 < 20; ++i) f.rows.push_back({{double(i), double(i + 1), double(i + 2)}});
    std::mt19937 rng(7);
    for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        const std::string good = encodePly(format, {v, f});
        for (int trial = 0; trial < 300; ++trial) {
            std::string bad = good;
            const int edits = 1 + int(rng() % 4);
            for (int e = 0; e < edits; ++e) bad[rng() % bad.size()] = char(rng() % 256);
            if (trial % 3 == 0) bad.resize(rng() % bad.size());
            writeBytes(tmp.path / "damaged.ply", bad);
            try {
                const ScanData s = readPly(tmp.path / "damaged.ply");
                for (const auto& t : s.triangles)
                    for (int k = 0; k < 3; ++k) ASSERT_TRUE(t[k] >= 0 && size_t(t[k]) < s.points.size());
            } catch (const InputError& e) {
                ASSERT_TRUE(contains(e.what(), "damaged.ply")) << e.what();
            }
        }
    }
}

// Found by FuzzPlyFile: an element without properties holds no bytes, so its count, however
// large, costs nothing to skip (2e16 of them looped for days).
TEST(PlyFile, AnElementWithoutPropertiesIsSkippedWhateverItsCount)
{
    TempDir tmp;
    const fs::path file = tmp.path / "empty-element.ply";
    writeBytes(file, "ply\nformat ascii 1.0\nelement junk 20000000000000000\nelement vertex 1\nproperty float x\n"
                     "property float y\nproperty float z\nend_header\n1 2 3\n");
    const ScanData s = readPly(file);
    ASSERT_EQ(s.points.size(), 1u);
    EXPECT_EQ(s.points[0], Eigen::Vector3f(1, 2, 3));
}

// Found by FuzzPlyFile: a list length far beyond any integer (5e88 in ASCII) is refused as
// truncated data, without converting it to an integer first (undefined behaviour).
TEST(PlyFile, AListLengthBeyondAnyIntegerIsTruncatedData)
{
    TempDir tmp;
    const fs::path file = tmp.path / "vast-list.ply";
    writeBytes(file, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                     "element face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                     "5.5e88 0 1 2\n");
    const std::string msg = messageOf<InputError>([&] { readPly(file); });
    EXPECT_TRUE(contains(msg, "vast-list.ply")) << msg;
    EXPECT_TRUE(contains(msg, "expected 1 faces, file ends after 0")) << msg;
}
