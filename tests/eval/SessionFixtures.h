#pragma once
// A scene for the simulated-session tests: the labelling tests' plane (1 cm voxels, 60 x 60) in
// three colour bands, x < -10, -10 <= x < 10 and x >= 10. Ground truth on the z = 0 voxels: class
// 1 on the first band, 2 on the others; instances 5, 9 and 12, one per band.
#include "../label/LabelFixtures.h"

namespace vdbpaint::test {

/// The band of voxel column @a x: 0, 1 or 2.
inline int sessionBand(int x) { return x < -10 ? 0 : x < 10 ? 1 : 2; }

inline Scene sessionScene(bool groundTruth = true, bool instances = true)
{
    const openvdb::Vec3f colours[3] = {{0.8f, 0.1f, 0.1f}, {0.1f, 0.1f, 0.8f}, {0.1f, 0.7f, 0.1f}};
    Scene scene = colouredPlane([&](int x, int) { return colours[sessionBand(x)]; });
    if (!groundTruth) return scene;
    scene.gtLabel = scene.createLabelGrid("gt_label");
    if (instances) scene.gtInstance = scene.createLabelGrid("gt_instance");
    const int instanceOf[3] = {5, 9, 12};
    for (int x = -kPlaneHalfWidth; x < kPlaneHalfWidth; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y) {
            scene.gtLabel->tree().setValueOn(openvdb::Coord(x, y, 0), sessionBand(x) == 0 ? 1 : 2);
            if (instances) scene.gtInstance->tree().setValueOn(openvdb::Coord(x, y, 0), instanceOf[sessionBand(x)]);
        }
    return scene;
}

} // namespace vdbpaint::test
