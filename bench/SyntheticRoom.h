#pragma once
// The benchmarks' fallback scene when the shared data folder is missing: an 8 x 6 x 3 m room (floor and
// four walls, normals inwards) with two boxes on the floor, exact signed distances in the band.
#include "vdbpaint/scene/Scene.h"

#include <cmath>

namespace vdbpaint::bench {

/// An axis-aligned rectangle @a face (index space, flat along @a axis) whose normal points to
/// @a facing (+1 or -1), coloured @a rgb; with @a checker, two shades in 10-voxel squares. The
/// band covers every voxel within the scene's truncation; where rectangles meet, the nearer
/// surface's distance wins.
inline void addRectangle(Scene& scene, openvdb::CoordBBox face, int axis, int facing, const openvdb::Vec3f& rgb, bool checker)
{
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    const double voxel = scene.voxelSize();
    const int level = face.min()[axis];
    const int band = static_cast<int>(std::ceil(scene.truncation() / voxel)) - 1;
    face.min()[axis] -= band;
    face.max()[axis] += band;
    for (auto it = face.beginXYZ(); it; ++it) {
        const openvdb::Coord ijk = *it;
        const float s = static_cast<float>(facing * (ijk[axis] - level) * voxel);
        if (sdf.isValueOn(ijk) && std::abs(sdf.getValue(ijk)) < std::abs(s)) continue;
        sdf.setValue(ijk, s);
        weight.setValue(ijk, 1.0f);
        const float shade = checker && ((ijk.x() / 5 + ijk.y() / 5 + ijk.z() / 5) & 1) ? 1.0f : 0.8f;
        color.setValue(ijk, checker ? rgb * shade : rgb);
    }
}

/// The room at @a voxel metres with @a truncation (metres), 400 x 300 x 150 voxels at 2 cm.
inline Scene syntheticRoom(double voxel, double truncation, bool checker)
{
    using openvdb::Coord;
    using openvdb::CoordBBox;
    Scene scene(voxel, truncation);
    const int X = 400, Y = 300, Z = 150;
    const auto add = [&](const CoordBBox& face, int axis, int facing, const openvdb::Vec3f& rgb) {
        addRectangle(scene, face, axis, facing, rgb, checker);
    };
    add(CoordBBox(Coord(0, 0, 0), Coord(X, Y, 0)), 2, 1, {0.6f, 0.5f, 0.4f});
    add(CoordBBox(Coord(0, 0, 0), Coord(0, Y, Z)), 0, 1, {0.9f, 0.9f, 0.8f});
    add(CoordBBox(Coord(X, 0, 0), Coord(X, Y, Z)), 0, -1, {0.8f, 0.9f, 0.9f});
    add(CoordBBox(Coord(0, 0, 0), Coord(X, 0, Z)), 1, 1, {0.7f, 0.7f, 0.9f});
    add(CoordBBox(Coord(0, Y, 0), Coord(X, Y, Z)), 1, -1, {0.9f, 0.7f, 0.7f});
    const openvdb::Vec3f boxColors[] = {{0.2f, 0.6f, 0.2f}, {0.3f, 0.2f, 0.1f}};
    for (int b = 0; b < 2; ++b) {
        const Coord lo(60 + 180 * b, 100, 1), hi(160 + 180 * b, 150, 50);
        add(CoordBBox(Coord(lo.x(), lo.y(), hi.z()), hi), 2, 1, boxColors[b]);
        add(CoordBBox(lo, Coord(lo.x(), hi.y(), hi.z())), 0, -1, boxColors[b]);
        add(CoordBBox(Coord(hi.x(), lo.y(), lo.z()), hi), 0, 1, boxColors[b]);
        add(CoordBBox(lo, Coord(hi.x(), lo.y(), hi.z())), 1, -1, boxColors[b]);
        add(CoordBBox(Coord(lo.x(), hi.y(), lo.z()), hi), 1, 1, boxColors[b]);
    }
    return scene;
}

} // namespace vdbpaint::bench
