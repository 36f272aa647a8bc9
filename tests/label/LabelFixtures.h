#pragma once
// Hand-built scenes for the labelling tests: a plane z = 0 whose two halves (x < 0, x >= 0)
// differ in colour, with an exact signed distance in the band; a floor meeting a wall.
#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

namespace vdbpaint::test {

constexpr double kPlaneVoxel = 0.01;
constexpr int kPlaneHalfWidth = 30; ///< voxels each side of x = 0 and y = 0

/// The plane with colour @a colorAt(x, y) (voxel indices).
template <typename ColorAt>
Scene colouredPlane(const ColorAt& colorAt)
{
    Scene scene(kPlaneVoxel, 4 * kPlaneVoxel);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    for (int x = -kPlaneHalfWidth; x < kPlaneHalfWidth; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y)
            for (int z = -3; z <= 3; ++z) {
                const openvdb::Coord ijk(x, y, z);
                sdf.setValue(ijk, static_cast<float>(z * kPlaneVoxel));
                weight.setValue(ijk, 1.0f);
                color.setValue(ijk, colorAt(x, y));
            }
    std::istringstream classes("0 background\n1 red\n2 blue\n3 spare\n");
    scene.classes = ClassTable::parse(classes, "test classes");
    return scene;
}

/// A floor (z = 0) and a wall (x = 0) meeting in a concave crease, both the same colour. With
/// @a bumpVoxels > 0 every voxel's sdf moves by up to that many voxels (a fixed hash), so that
/// neighbouring sdf gradients differ as on a point scan.
inline Scene floorAndWall(float bumpVoxels = 0.0f)
{
    Scene scene(kPlaneVoxel, 4 * kPlaneVoxel);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    for (int x = -3; x < 40; ++x)
        for (int y = 0; y < 30; ++y)
            for (int z = -3; z < 40; ++z) {
                const uint32_t hash = (uint32_t(x) * 73856093u) ^ (uint32_t(y) * 19349663u) ^ (uint32_t(z) * 83492791u);
                const float bump = bumpVoxels * (float(hash % 1001) / 500.0f - 1.0f);
                const float d = float((std::min(x, z) + bump) * kPlaneVoxel); // free space at x > 0 and z > 0
                if (std::abs(d) > 3.5f * kPlaneVoxel) continue;
                sdf.setValue(openvdb::Coord(x, y, z), d);
                weight.setValue(openvdb::Coord(x, y, z), 1.0f);
                color.setValue(openvdb::Coord(x, y, z), openvdb::Vec3f(0.5f));
            }
    return scene;
}

inline Scene twoColourPlane(const openvdb::Vec3f& left = {0.8f, 0.1f, 0.1f}, const openvdb::Vec3f& right = {0.1f, 0.1f, 0.8f})
{
    return colouredPlane([&](int x, int) { return x < 0 ? left : right; });
}

/// The label of the surface voxel (z = 0) at (x, y), 0 when absent.
inline int surfaceLabel(const Scene& scene, int x, int y)
{
    return scene.label ? scene.label->tree().getValue(openvdb::Coord(x, y, 0)) : 0;
}

/// A one-point paint stroke (a dab) of @a radius metres at (x, y) on the plane.
inline Stroke paintAt(int classId, double x, double y, double radius = 0.03)
{
    Stroke s;
    s.kind = Stroke::Kind::Paint;
    s.classId = classId;
    s.radius = radius;
    s.points = {Eigen::Vector3d(x, y, 0.0)};
    return s;
}

/// Fraction of the surface voxels of the half-plane (x < 0 or x >= 0) with label @a id.
inline double halfFraction(const Scene& scene, bool left, int id)
{
    int hits = 0, total = 0;
    for (int x = left ? -kPlaneHalfWidth : 0; x < (left ? 0 : kPlaneHalfWidth); ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y, ++total) hits += surfaceLabel(scene, x, y) == id;
    return double(hits) / total;
}

} // namespace vdbpaint::test
