#pragma once
/// @file Surface.h
/// @brief The fused surface as a true narrow-band level set, and as a triangle mesh.
///
/// A fused TSDF holds projective distances (along the optical axis), which overestimate the
/// distance to an oblique surface by 1/cos of the viewing angle, and it is only defined where a
/// camera looked: behind the band lie unobserved voxels holding the (positive) background, so a
/// naive zero-crossing search finds a false surface at the back of every band.
/// - redistancedSurface() takes the exact Euclidean distance to that mesh
///   (tools::meshToVolume, unsigned, one truncation either side) and gives it the sign of the
///   fused distance; voxels never observed are signed by tools::signedFloodFill. The result has
///   |grad| close to 1, as Houdini's and Blender's SDF tools expect, and only the real surface as
///   its zero crossing. (OpenVDB's fast sweeping, tried first, moved the noisy zero crossing:
///   median error at measured points 5.2 mm against 4.3 mm for the fused TSDF.)
/// - extractTriangleMesh() runs tools::VolumeToMesh (adaptivity 0) restricted to cells whose
///   corners were all observed, and triangulates its quads, wound counter-clockwise seen from
///   outside (the side the camera saw), with per-vertex colour (and label when the scene has one).

#include "vdbpaint/scene/Scene.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace vdbpaint {

/// A re-distanced level set ("surface") over the observed voxels, background = truncation,
/// inactive values signed by tools::signedFloodFill.
openvdb::FloatGrid::Ptr redistancedSurface(const Scene& scene);

/// Voxels whose 26 neighbours are all observed: the cells that may be polygonised.
openvdb::BoolGrid::Ptr meshableCells(const Scene& scene);

struct TriangleMesh {
    std::vector<openvdb::Vec3s> points;                ///< world coordinates, metres
    std::vector<openvdb::Vec3I> triangles;             ///< counter-clockwise seen from outside
    std::vector<std::array<uint8_t, 3>> colors;        ///< per vertex RGB, empty if no colour
    std::vector<int32_t> labels;                       ///< per vertex class id, empty if no labels
};

/// Extracts the zero crossing of the fused signed distance (per-vertex colour when @a withColor).
TriangleMesh extractTriangleMesh(const Scene& scene, bool withColor = true);

/// Writes a binary little-endian PLY (vertex x y z float, red green blue uchar, label int and
/// scalar_label float when labelled; face list uchar int vertex_indices) through a temporary file
/// and a rename. @throw InputError naming the file on failure.
void writePly(const std::filesystem::path& file, const TriangleMesh& mesh);

} // namespace vdbpaint
