#pragma once
/// @file Surface.h
/// @brief The fused surface as a true narrow-band level set, and as a triangle mesh.
///
/// A fused TSDF holds projective distances (along the optical axis), which overestimate the
/// distance to an oblique surface by 1/cos of the viewing angle, and it is only defined where a
/// camera looked: behind the band lie unobserved voxels holding the (positive) background, so a
/// naive zero-crossing search finds a false surface at the back of every band.
/// - redistancedSurface() first gives the unobserved voxels next to the band the sign of their
///   observed neighbours (so the only sign changes left are the real surface), then re-solves the
///   Eikonal equation on the observed voxels with OpenVDB's fast sweeping (tools::sdfToSdf), so
///   |grad| is close to 1, as Houdini's and Blender's SDF tools expect.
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

/// Extracts the zero crossing of the fused signed distance.
TriangleMesh extractTriangleMesh(const Scene& scene);

/// Writes a binary little-endian PLY (vertex x y z float, red green blue uchar, label int and
/// scalar_label float when labelled; face list uchar int vertex_indices) through a temporary file
/// and a rename. @throw InputError naming the file on failure.
void writePly(const std::filesystem::path& file, const TriangleMesh& mesh);

} // namespace vdbpaint
