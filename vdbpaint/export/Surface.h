#pragma once
/// @file Surface.h
/// @brief The fused surface as a true narrow-band level set, and as a triangle mesh.
///
/// A fused TSDF holds projective distances (along the optical axis), which overestimate the
/// distance to an oblique surface by 1/cos of the viewing angle, and it is only defined where a
/// camera looked: behind the band lie unobserved voxels holding the (positive) background, so a
/// naive zero-crossing search finds a false surface at the back of every band.
/// - redistancedSurface() keeps the fused zero crossing and makes |grad| = 1 around it, as
///   Houdini's and Blender's SDF tools expect: each observed voxel next to a sign change between
///   two observed voxels gets its distance to the plane through those crossings (OpenVDB's fast
///   sweeping initialisation, but blind to unobserved neighbours, so the back of the band is no
///   crossing); tools::FastSweeping solves for the other observed voxels from these. Unobserved
///   voxels stay inactive and are signed by tools::signedFloodFill. docs/performance.md#fusion has
///   its accuracy on 7-Scenes.
/// - extractTriangleMesh() runs tools::VolumeToMesh (adaptivity 0) restricted to cells whose
///   corners were all observed, and triangulates its quads, wound counter-clockwise seen from
///   outside (the side the camera saw), with per-vertex colour (and label when the scene has one).
///   io/PlyFile.h writes it.

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/Scene.h"

namespace vdbpaint {

/// A re-distanced level set ("surface") active on the observed voxels, with the fused zero
/// crossing, values clamped to +-truncation, background = truncation, inactive values signed by
/// tools::signedFloodFill. Empty when no two observed neighbours differ in sign.
openvdb::FloatGrid::Ptr redistancedSurface(const Scene& scene);

/// Voxels whose 26 neighbours are all observed: the cells that may be polygonised.
openvdb::BoolGrid::Ptr meshableCells(const Scene& scene);

/// Extracts the zero crossing of the fused signed distance (per-vertex colour when @a withColor).
TriangleMesh extractTriangleMesh(const Scene& scene, bool withColor = true);

/// Replaces the vertex colours of a labelled @a mesh by its classes' display colours (unlabelled
/// vertices grey), so that any mesh viewer shows the labels. @throw InputError when the mesh has
/// no labels.
void colorVerticesByLabel(TriangleMesh& mesh, const ClassTable& classes);

} // namespace vdbpaint
