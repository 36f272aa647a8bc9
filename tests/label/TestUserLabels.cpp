#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/UserLabels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

using namespace vdbpaint;
using openvdb::Coord;

namespace {

constexpr double kVoxel = 0.01;
constexpr int kHalf = 20; ///< the plane covers x, y in -20..20 voxels, z in -3..3

/// The plane z = 0, sdf = 0.6 k voxels at z index k: the surface voxels (|sdf| <= 1 voxel) are
/// the layers k = -1, 0, 1. Classes 1 "wall" and 2 "floor".
Scene planeScene()
{
    Scene scene(kVoxel, 4 * kVoxel);
    openvdb::FloatGrid::Accessor acc = scene.sdf->getAccessor();
    for (int i = -kHalf; i <= kHalf; ++i)
        for (int j = -kHalf; j <= kHalf; ++j)
            for (int k = -3; k <= 3; ++k) acc.setValueOn(Coord(i, j, k), float(0.6 * k * kVoxel));
    scene.classes.add("wall");
    scene.classes.add("floor");
    return scene;
}

std::map<Coord, int> labels(const Scene& scene)
{
    std::map<Coord, int> out;
    if (scene.userLabel)
        for (auto it = scene.userLabel->cbeginValueOn(); it; ++it) out[it.getCoord()] = *it;
    return out;
}

/// Every surface voxel of planeScene() for which @a inside(i, j, k) holds, labelled @a id.
template <typename Inside>
std::map<Coord, int> expected(int id, const Inside& inside)
{
    std::map<Coord, int> out;
    for (int i = -kHalf; i <= kHalf; ++i)
        for (int j = -kHalf; j <= kHalf; ++j)
            for (int k = -1; k <= 1; ++k)
                if (inside(i, j, k)) out[Coord(i, j, k)] = id;
    return out;
}

Eigen::Vector3d worldOfIndex(double i, double j, double k) { return Eigen::Vector3d(i, j, k) * kVoxel; }

} // namespace

TEST(UserLabels, PaintLabelsOnlySurfaceVoxelsWithinRadius)
{
    Scene scene = planeScene();
    EXPECT_FALSE(scene.userLabel);
    const UserLabelEdit edit = paintUserLabels(scene, 1, 5.5 * kVoxel, {worldOfIndex(0, 0, 0)});
    ASSERT_TRUE(scene.userLabel);
    const auto want = expected(1, [](int i, int j, int k) { return i * i + j * j + k * k <= 30.25; });
    EXPECT_EQ(labels(scene), want);
    EXPECT_EQ(edit.changes.size(), want.size());
    // Not the voxel off the surface (|sdf| = 1.2 voxels) right under the brush, nor beyond the radius.
    EXPECT_FALSE(scene.userLabel->tree().isValueOn(Coord(0, 0, 2)));
    EXPECT_FALSE(scene.userLabel->tree().isValueOn(Coord(6, 0, 0)));
    EXPECT_TRUE(scene.userLabel->tree().isValueOn(Coord(5, 0, 0)));
    for (size_t c = 0; c < edit.changes.size(); ++c) {
        EXPECT_EQ(edit.changes[c].before, 0);
        EXPECT_EQ(edit.changes[c].after, 1);
        if (c > 0) {
            EXPECT_TRUE(edit.changes[c - 1].ijk < edit.changes[c].ijk);
        }
    }
    EXPECT_EQ(edit.bounds(), openvdb::CoordBBox(Coord(-5, -5, -1), Coord(5, 5, 1)));
    EXPECT_TRUE(UserLabelEdit().bounds().empty());
    // The same paint again changes nothing.
    EXPECT_TRUE(paintUserLabels(scene, 1, 5.5 * kVoxel, {worldOfIndex(0, 0, 0)}).changes.empty());
}

TEST(UserLabels, PaintFollowsThePolylineIncludingItsEnds)
{
    Scene scene = planeScene();
    paintUserLabels(scene, 2, 2.5 * kVoxel, {worldOfIndex(-10, 0, 0), worldOfIndex(10, 0, 0), worldOfIndex(10, 12, 0)});
    // Two capsules: along x at y = 0 for |x| <= 10, and along y at x = 10 for 0 <= y <= 12.
    const auto capsule = [](double along, double lo, double hi, double across) {
        const double d = along < lo ? lo - along : along > hi ? along - hi : 0.0;
        return d * d + across <= 6.25;
    };
    EXPECT_EQ(labels(scene), expected(2, [&](int i, int j, int k) {
                  return capsule(i, -10, 10, j * j + k * k) || capsule(j, 0, 12, (i - 10) * (i - 10) + k * k);
              }));
}

TEST(UserLabels, BrushLargerThanTheSceneLabelsEverySurfaceVoxel)
{
    Scene scene = planeScene();
    const UserLabelEdit edit = paintUserLabels(scene, 1, 10.0, {worldOfIndex(0, 0, 0)});
    EXPECT_EQ(edit.changes.size(), size_t(41 * 41 * 3));
    EXPECT_EQ(labels(scene), expected(1, [](int, int, int) { return true; }));
}

TEST(UserLabels, PaintOverAnotherClassThenUndoAndRedo)
{
    Scene scene = planeScene();
    const UserLabelEdit first = paintUserLabels(scene, 1, 5.5 * kVoxel, {worldOfIndex(0, 0, 0)});
    const auto afterFirst = labels(scene);
    const UserLabelEdit second = paintUserLabels(scene, 2, 3.5 * kVoxel, {worldOfIndex(4, 0, 0)});
    const auto afterSecond = labels(scene);
    size_t overpainted = 0;
    for (const auto& c : second.changes) {
        EXPECT_EQ(c.after, 2);
        EXPECT_EQ(c.before, afterFirst.count(c.ijk) ? 1 : 0);
        overpainted += c.before == 1;
        EXPECT_EQ(afterSecond.at(c.ijk), 2);
    }
    EXPECT_GT(overpainted, 0u);
    EXPECT_LT(overpainted, second.changes.size()); // it also reached unlabelled voxels

    undo(scene, second);
    EXPECT_EQ(labels(scene), afterFirst);
    undo(scene, first);
    EXPECT_TRUE(labels(scene).empty());
    EXPECT_EQ(scene.userLabel->tree().leafCount(), 0u);
    redo(scene, first);
    redo(scene, second);
    EXPECT_EQ(labels(scene), afterSecond);
}

TEST(UserLabels, EraseThenUndoAndRedo)
{
    Scene scene = planeScene();
    paintUserLabels(scene, 1, 5.5 * kVoxel, {worldOfIndex(0, 0, 0)});
    paintUserLabels(scene, 2, 3.5 * kVoxel, {worldOfIndex(12, 12, 0)});
    const auto painted = labels(scene);
    const UserLabelEdit erase = eraseUserLabels(scene, 3.5 * kVoxel, {worldOfIndex(-5, 0, 0), worldOfIndex(5, 0, 0)});
    auto remaining = painted;
    for (auto it = remaining.begin(); it != remaining.end();) {
        const Coord& c = it->first;
        const int dx = std::max(0, std::abs(c.x()) - 5);
        const bool near = dx * dx + c.y() * c.y() + c.z() * c.z() <= 12.25;
        it = near ? remaining.erase(it) : std::next(it);
    }
    EXPECT_EQ(labels(scene), remaining);
    EXPECT_EQ(erase.changes.size(), painted.size() - remaining.size());
    for (const auto& c : erase.changes) {
        EXPECT_EQ(c.before, 1);
        EXPECT_EQ(c.after, 0);
        EXPECT_EQ(scene.userLabel->tree().getValue(c.ijk), 0);
    }
    undo(scene, erase);
    EXPECT_EQ(labels(scene), painted);
    redo(scene, erase);
    EXPECT_EQ(labels(scene), remaining);

    // Erasing everything leaves no leaves behind.
    eraseUserLabels(scene, 10.0, {worldOfIndex(0, 0, 0)});
    EXPECT_TRUE(labels(scene).empty());
    EXPECT_EQ(scene.userLabel->tree().leafCount(), 0u);
}

TEST(UserLabels, RejectsBadClassRadiusAndPoints)
{
    Scene scene = planeScene();
    EXPECT_THROW(paintUserLabels(scene, 0, 0.05, {worldOfIndex(0, 0, 0)}), InputError);
    EXPECT_THROW(paintUserLabels(scene, 99, 0.05, {worldOfIndex(0, 0, 0)}), InputError);
    EXPECT_THROW(paintUserLabels(scene, 1, 0.0, {worldOfIndex(0, 0, 0)}), InputError);
    EXPECT_THROW(paintUserLabels(scene, 1, 0.05, {}), InputError);
    EXPECT_THROW(paintUserLabels(scene, 1, 0.05, {Eigen::Vector3d(0, NAN, 0)}), InputError);
    EXPECT_THROW(eraseUserLabels(scene, -1.0, {worldOfIndex(0, 0, 0)}), InputError);
    // Nothing painted yet: erasing is a no-op.
    EXPECT_TRUE(eraseUserLabels(scene, 0.05, {worldOfIndex(0, 0, 0)}).changes.empty());
}
