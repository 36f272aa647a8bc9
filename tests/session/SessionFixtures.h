#pragma once
// A thin slab (3 voxels thick, both faces observed) in front of a camera, for the tests of what
// a view sees and what the brush may paint.
#include "vdbpaint/core/Camera.h"
#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <sstream>
#include <string>

namespace vdbpaint::test {

constexpr double kSlabVoxel = 0.01;
constexpr int kSlabHalfWidth = 40; ///< voxels each side of x = 0 and y = 0

/// Occupies index z in (0, 3): signed distance |z - 1.5| - 1.5 voxels, so the front face (z = 0)
/// looks to -z, the back face (z = 3) to +z. Red for x < 0, blue for x >= 0.
inline Scene slabScene()
{
    Scene scene(kSlabVoxel, 4 * kSlabVoxel);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    for (int x = -kSlabHalfWidth; x < kSlabHalfWidth; ++x)
        for (int y = -kSlabHalfWidth; y < kSlabHalfWidth; ++y)
            for (int z = -3; z <= 6; ++z) {
                const openvdb::Coord ijk(x, y, z);
                sdf.setValue(ijk, static_cast<float>((std::abs(z - 1.5) - 1.5) * kSlabVoxel));
                weight.setValue(ijk, 1.0f);
                color.setValue(ijk, x < 0 ? openvdb::Vec3f(0.8f, 0.1f, 0.1f) : openvdb::Vec3f(0.1f, 0.1f, 0.8f));
            }
    std::istringstream classes("0 background\n1 red 255 0 0\n2 blue 0 0 255\n");
    scene.classes = ClassTable::parse(classes, "test classes");
    return scene;
}

/// A 160x120 camera 0.5 m in front of the slab's front face, looking along +z.
inline Intrinsics slabCamera() { return Intrinsics{160, 160, 79.5, 59.5, 160, 120}; }
inline Pose slabPose() { return lookAt({0, 0, -0.5}, {0, 0, 1}, {0, -1, 0}); }

/// A session-log drag line (without its time) seen by the slab's camera, in front of its front face.
inline std::string slabDragLine()
{
    Stroke drag;
    drag.kind = Stroke::Kind::Drag;
    drag.cameraToWorld = slabPose();
    drag.intrinsics = slabCamera();
    drag.nearDepth = 0.02;
    drag.farDepth = 2.0;
    return formatStroke(drag) + "\n";
}

} // namespace vdbpaint::test
