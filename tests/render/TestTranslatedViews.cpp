// A scene whose grids carry a translated transform, loaded from a file, is seen, picked, painted
// through the brush filter and fused into as the original is from a correspondingly moved camera.
#include "../TestData.h"
#include "../fusion/AnalyticFrames.h"

#include "vdbpaint/fusion/TsdfIntegrator.h"
#include "vdbpaint/render/SurfaceView.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A sphere in front of a wall, 1 cm voxels.
auto sphereAndWall()
{
    return [](const Eigen::Vector3d& o, const Eigen::Vector3d& dir) {
        const std::optional<double> s = sphereHit({0.05, 0.0, 0.8}, 0.15)(o, dir), w = planeHit({0, 0, 1}, 1.2)(o, dir);
        return s ? s : w;
    };
}

Pose moved(Pose pose, const Eigen::Vector3d& offset)
{
    pose.pretranslate(offset);
    return pose;
}

/// @a scene saved with its transform translated by @a offset, and loaded again.
Scene translatedCopy(const Scene& scene, const Eigen::Vector3d& offset, const TempDir& tmp)
{
    scene.save(tmp.path / "original.vdb");
    openvdb::MetaMap::Ptr meta;
    const openvdb::GridPtrVecPtr grids = readVdb(tmp.path / "original.vdb", &meta);
    const openvdb::math::Transform::Ptr xform = scene.transform()->copy();
    xform->postTranslate(openvdb::Vec3d(offset.x(), offset.y(), offset.z()));
    for (const openvdb::GridBase::Ptr& g : *grids) g->setTransform(xform);
    meta->removeMeta("vdbpaint_checksum"); // as a DCC tool's save drops it: the grids were moved
    writeVdbAtomically(tmp.path / "moved.vdb", *grids, *meta);
    return Scene::load(tmp.path / "moved.vdb");
}

} // namespace

class TranslatedView : public ::testing::TestWithParam<Eigen::Vector3d> {};

TEST_P(TranslatedView, PicksSeesAndFusesAsTheOriginal)
{
    const Eigen::Vector3d offset = GetParam();
    const Intrinsics k = testCamera(160, 120);
    const Pose first = lookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), second = lookAt({0.3, 0.1, 0.05}, {0, 0, 0.9}, {0, -1, 0});
    Scene a(0.01, 0.04);
    TsdfIntegrator(a, FusionParams{}).integrate(renderFrame(k, first, sphereAndWall()));
    TempDir tmp;
    Scene b = translatedCopy(a, offset, tmp);
    ASSERT_TRUE(b.indexOrigin().eq(openvdb::Vec3d(offset.x(), offset.y(), offset.z()), 1e-12));

    // Fusion continues the loaded scene: the second view lands in the same voxels.
    TsdfIntegrator(a, FusionParams{}).integrate(renderFrame(k, second, sphereAndWall()));
    RgbdFrame movedView = renderFrame(k, second, sphereAndWall()); // the same depth, seen from the moved camera
    movedView.cameraToWorld = moved(second, offset);
    TsdfIntegrator(b, FusionParams{}).integrate(movedView);
    ASSERT_EQ(a.sdf->activeVoxelCount(), b.sdf->activeVoxelCount());
    auto bSdf = b.sdf->getConstAccessor();
    for (auto it = a.sdf->cbeginValueOn(); it; ++it) {
        float v = 0;
        ASSERT_TRUE(bSdf.probeValue(it.getCoord(), v)) << it.getCoord();
        ASSERT_NEAR(v, *it, 1e-5f) << it.getCoord();
    }

    // Picking and the brush's visibility filter see the same surface, moved.
    const SurfaceView va(a, k, second), vb(b, k, moved(second, offset));
    EXPECT_GT(va.surfacePixels(), 160u * 120u / 2);
    EXPECT_EQ(va.surfacePixels(), vb.surfacePixels());
    for (const auto& [u, v] : {std::pair{80.0, 60.0}, {20.5, 30.25}, {150.0, 100.0}, {100.0, 20.0}}) {
        const std::optional<Eigen::Vector3d> pa = va.pick(u, v), pb = vb.pick(u, v);
        ASSERT_EQ(pa.has_value(), pb.has_value()) << u << "," << v;
        if (pa) {
            EXPECT_LT((*pb - offset - *pa).norm(), 1e-4) << u << "," << v;
        }
    }
    const auto seenA = va.visibleVoxels(a), seenB = vb.visibleVoxels(b);
    size_t seen = 0, differ = 0;
    for (auto it = a.sdf->cbeginValueOn(); it; ++it) {
        const bool s = seenA(it.getCoord());
        seen += s;
        differ += s != seenB(it.getCoord());
    }
    EXPECT_GT(seen, 1000u);
    EXPECT_LE(differ, seen / 1000) << "voxels the brush would paint in one scene and not the other";
}

INSTANTIATE_TEST_SUITE_P(Offsets, TranslatedView,
                         ::testing::Values(Eigen::Vector3d(1.0, -0.37, 0.253), Eigen::Vector3d(0.005, 0.005, 0.005)));
