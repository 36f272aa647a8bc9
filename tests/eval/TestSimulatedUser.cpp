#include "vdbpaint/core/Error.h"
#include "vdbpaint/eval/SimulatedUser.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <map>
#include <set>

using namespace vdbpaint;
using openvdb::Coord;

namespace {

/// Instance 1: 450 voxels of class 1. Instance 2: 200 voxels, 120 of class 2 and 80 of class 1.
/// Instance 3: 50 voxels, 30 of them without gt_label (so class 0). Instance 5: one voxel of
/// class 1. Plus 100 voxels of class 2 in no instance.
Scene gtScene()
{
    Scene scene(0.02, 0.08);
    scene.classes.add("chair");
    scene.classes.add("table");
    scene.gtLabel = scene.createLabelGrid("gt_label");
    scene.gtInstance = scene.createLabelGrid("gt_instance");
    auto label = scene.gtLabel->getAccessor();
    auto instance = scene.gtInstance->getAccessor();
    const auto put = [&](const Coord& c, int inst, int cls) {
        if (inst) instance.setValueOn(c, inst);
        if (cls) label.setValueOn(c, cls);
    };
    for (int i = 0; i < 15; ++i)
        for (int j = 0; j < 30; ++j) put(Coord(i, j, 0), 1, 1);
    for (int i = 0; i < 200; ++i) put(Coord(40 + i % 20, -10 - i / 20, 3), 2, i < 120 ? 2 : 1);
    for (int i = 0; i < 50; ++i) put(Coord(-30, i, -7), 3, i < 30 ? 0 : 1);
    put(Coord(100, 100, 100), 5, 1);
    for (int i = 0; i < 100; ++i) put(Coord(i, 60, 0), 0, 2);
    return scene;
}

SimulatedUserParams params(int perDab, uint64_t seed = 1)
{
    SimulatedUserParams p;
    p.pointsPerDab = perDab;
    p.seed = seed;
    return p;
}

std::vector<Eigen::Vector3d> points(const std::vector<Stroke>& dabs)
{
    std::vector<Eigen::Vector3d> out;
    for (const Stroke& d : dabs) out.insert(out.end(), d.points.begin(), d.points.end());
    return out;
}

} // namespace

TEST(SimulatedUser, DabCountIsCeilOfVoxelsOverPointsPerDab)
{
    const Scene scene = gtScene();
    size_t instances = 0;
    EXPECT_EQ(simulateDabs(scene, params(200), &instances).size(), 3u + 1u + 1u);
    EXPECT_EQ(instances, 3u); // instance 3 has class 0
    EXPECT_EQ(simulateDabs(scene, params(7)).size(), 65u + 29u + 1u);
    // One dab per voxel: every voxel of the labelled instances once (drawn without replacement).
    const std::vector<Stroke> all = simulateDabs(scene, params(1));
    EXPECT_EQ(all.size(), 450u + 200u + 1u);
    std::set<Coord> distinct;
    for (const Eigen::Vector3d& p : points(all)) distinct.insert(Coord::round(scene.transform()->worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()))));
    EXPECT_EQ(distinct.size(), all.size());
}

TEST(SimulatedUser, EveryDabLiesOnItsInstanceWithTheMajorityClass)
{
    const Scene scene = gtScene();
    const std::map<int, int> classOf = {{1, 1}, {2, 2}, {5, 1}};
    std::map<int, size_t> dabsOf;
    for (const Stroke& dab : simulateDabs(scene, params(10, 3))) {
        EXPECT_EQ(dab.kind, Stroke::Kind::Paint);
        EXPECT_DOUBLE_EQ(dab.radius, 0.05);
        ASSERT_EQ(dab.points.size(), 1u);
        const openvdb::Vec3d ijk = scene.transform()->worldToIndex(openvdb::Vec3d(dab.points[0].x(), dab.points[0].y(), dab.points[0].z()));
        const Coord c = Coord::round(ijk);
        EXPECT_NEAR((ijk - c.asVec3d()).length(), 0.0, 1e-9) << "not at a voxel centre";
        const int instance = scene.gtInstance->tree().getValue(c);
        ASSERT_TRUE(classOf.count(instance)) << "dab on instance " << instance;
        EXPECT_EQ(dab.classId, classOf.at(instance));
        ++dabsOf[instance];
    }
    EXPECT_EQ(dabsOf[1], 45u);
    EXPECT_EQ(dabsOf[2], 20u);
    EXPECT_EQ(dabsOf[5], 1u);
}

TEST(SimulatedUser, DeterministicForASeedAndThreadCount)
{
    const Scene scene = gtScene();
    const auto a = points(simulateDabs(scene, params(20, 42)));
    EXPECT_EQ(a, points(simulateDabs(scene, params(20, 42))));
    std::vector<Eigen::Vector3d> serial;
    tbb::task_arena(1).execute([&] { serial = points(simulateDabs(scene, params(20, 42))); });
    EXPECT_EQ(a, serial);
    EXPECT_NE(a, points(simulateDabs(scene, params(20, 43))));
}

TEST(SimulatedUser, RejectsMissingGridsBadParametersAndUnknownClasses)
{
    Scene scene = gtScene();
    EXPECT_THROW(simulateDabs(scene, params(0)), InputError);
    SimulatedUserParams zeroRadius;
    zeroRadius.radius = 0;
    EXPECT_THROW(simulateDabs(scene, zeroRadius), InputError);
    Scene noClasses = gtScene();
    noClasses.classes = ClassTable();
    EXPECT_THROW(simulateDabs(noClasses, params(200)), InputError);
    scene.gtInstance.reset();
    EXPECT_THROW(simulateDabs(scene, params(200)), InputError);
}
