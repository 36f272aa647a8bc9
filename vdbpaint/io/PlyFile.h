#pragma once
/// @file PlyFile.h
/// @brief PLY files: reading scans (point clouds and triangle meshes), writing triangle meshes.
///
/// @code
/// ScanData scan = readPly("scene0000_00.labels.ply");   // throws InputError naming the file
/// writePly("mesh.ply", extractTriangleMesh(scene));      // export/Surface.h
/// @endcode
///
/// All three encodings (ascii, binary_little_endian, binary_big_endian) and every scalar type
/// (char uchar short ushort int uint float double, and the int8 ... float64 aliases) are read.
/// From element "vertex": x y z (required), nx ny nz, red green blue, label, instance; from
/// element "face": the list vertex_indices (or vertex_index), polygons split into fans. Other
/// elements and properties are skipped. Colours of integer type are scaled by their type's
/// maximum (uchar: 255), float colours are taken as 0..1 (clamped). Labels and instances of float
/// type are rounded.
///
/// Hand-written: no Debian package offers a maintained C++ PLY library (tinyply and happly are
/// not packaged).

#include <Eigen/Core>
#include <openvdb/Types.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

namespace vdbpaint {

/// A scan as read from a file; optional attributes are empty when the file lacks them, else they
/// have one entry per point.
struct ScanData {
    std::vector<Eigen::Vector3f> points;     ///< metres (the file's units)
    std::vector<Eigen::Vector3f> normals;    ///< as stored (not normalised)
    std::vector<Eigen::Vector3f> colors;     ///< RGB 0..1
    std::vector<int32_t> labels;             ///< class ids, 0 = unlabeled
    std::vector<int32_t> instances;          ///< instance ids, 0 = none
    std::vector<Eigen::Vector3i> triangles;  ///< vertex indices, in the file's winding order
};

/// @throw InputError naming @a file when it cannot be read, is not a PLY file, has a bad header
/// line (its number is given), an unsupported format, truncated data ("expected N vertices, file
/// ends after M"), a non-finite coordinate, or a face index out of range.
ScanData readPly(const std::filesystem::path& file);

/// A triangle mesh with optional per-vertex colour and class labels.
struct TriangleMesh {
    std::vector<openvdb::Vec3s> points;         ///< world coordinates, metres
    std::vector<openvdb::Vec3I> triangles;      ///< counter-clockwise seen from outside
    std::vector<std::array<uint8_t, 3>> colors; ///< per vertex RGB, empty if no colour
    std::vector<int32_t> labels;                ///< per vertex class id, empty if no labels
};

/// Writes a binary little-endian PLY (vertex x y z float, red green blue uchar, label int and
/// scalar_label float when labelled; face list uchar int vertex_indices) through a temporary file
/// and a rename; readPly() reads it back. @a creator, if not empty, goes into a comment line.
/// @throw InputError naming the file on failure (the previous file is kept).
void writePly(const std::filesystem::path& file, const TriangleMesh& mesh, std::string_view creator = {});

} // namespace vdbpaint
