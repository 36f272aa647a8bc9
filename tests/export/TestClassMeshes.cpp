#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/export/ClassMeshes.h"
#include "vdbpaint/export/Surface.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

struct Ball {
    openvdb::Vec3d centre;
    double radius;
    int label;
};

/// Two touching balls, a "chair" (class 1) and a "table/desk" (2), and a third one apart,
/// labelled 9 (missing from the table) or left unlabelled (0); exact distances in a 3-voxel band,
/// each voxel labelled by its nearest ball.
const std::vector<Ball> kBalls = {{{0.0, 0.0, 0.0}, 0.1, 1}, {{0.17, 0.0, 0.0}, 0.08, 2}, {{0.0, 0.3, 0.0}, 0.07, 9}};

Scene ballScene(int thirdLabel)
{
    Scene scene(0.01, 0.03);
    scene.classes.insert({1, "chair", {200, 10, 20}}, "test");
    scene.classes.insert({2, "table/desk", {10, 220, 30}}, "test");
    scene.label = scene.createLabelGrid("label");
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    auto label = scene.label->getAccessor();
    for (int x = -15; x <= 30; ++x)
        for (int y = -15; y <= 40; ++y)
            for (int z = -15; z <= 15; ++z) {
                const openvdb::Coord ijk(x, y, z);
                const openvdb::Vec3d p = scene.sdf->indexToWorld(ijk);
                double d = 1e9;
                int nearest = 0;
                for (const Ball& b : kBalls)
                    if ((p - b.centre).length() - b.radius < d) d = (p - b.centre).length() - b.radius, nearest = b.label;
                if (std::abs(d) > 0.03) continue;
                sdf.setValue(ijk, static_cast<float>(d));
                weight.setValue(ijk, 1.0f);
                color.setValue(ijk, openvdb::Vec3f(0.5f));
                label.setValue(ijk, nearest == 9 ? thirdLabel : nearest);
            }
    return scene;
}

/// The distance of @a p to the surface of the ball labelled @a label.
double offBall(const openvdb::Vec3s& p, int label)
{
    for (const Ball& b : kBalls)
        if (b.label == label) return std::abs((openvdb::Vec3d(p) - b.centre).length() - b.radius);
    return 1e9;
}

} // namespace

TEST(ClassMeshes, OneMeshPerClassOnItsObject)
{
    TempDir tmp;
    const Scene scene = ballScene(9);
    const std::vector<ClassMesh> parts = exportClassMeshes(scene, tmp.path / "meshes" / "kitchen");
    ASSERT_EQ(parts.size(), 3u);
    std::set<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(tmp.path / "meshes" / "kitchen"))
        files.insert(entry.path().filename().string());
    EXPECT_EQ(files, (std::set<std::string>{"chair.ply", "table_desk.ply", "class_9.ply"}));

    size_t triangles = 0;
    for (const ClassMesh& part : parts) {
        const ScanData read = readPly(tmp.path / "meshes" / "kitchen" / part.fileName);
        ASSERT_EQ(read.triangles.size(), part.mesh.triangles.size()) << part.fileName;
        ASSERT_GT(read.triangles.size(), 100u) << part.fileName;
        ASSERT_EQ(read.colors.size(), read.points.size()) << part.fileName;
        for (int32_t l : read.labels) ASSERT_EQ(l, part.label) << part.fileName;
        // Every vertex lies on its object; only along the seam of the touching balls may a
        // vertex be off it, by at most a voxel and a half.
        size_t onIt = 0;
        for (const auto& p : part.mesh.points) {
            ASSERT_LT(offBall(p, part.label), 0.015) << part.fileName << " " << p;
            onIt += offBall(p, part.label) < 0.005;
        }
        EXPECT_GT(onIt, part.mesh.points.size() * 95 / 100) << part.fileName;
        triangles += part.mesh.triangles.size();
    }
    EXPECT_EQ(triangles, extractTriangleMesh(scene).triangles.size()) << "the pieces make up the whole mesh";
}

TEST(ClassMeshes, UnlabelledTrianglesGoToUnlabelledPly)
{
    TempDir tmp;
    const std::vector<ClassMesh> parts = exportClassMeshes(ballScene(0), tmp.path, {true, "test"});
    ASSERT_EQ(parts.size(), 3u);
    EXPECT_EQ(parts[0].label, 0);
    EXPECT_EQ(parts[0].fileName, "unlabelled.ply");
    EXPECT_TRUE(std::filesystem::is_regular_file(tmp.path / "unlabelled.ply"));
    // Coloured by class: the chair's vertices carry the chair's colour.
    ASSERT_EQ(parts[1].fileName, "chair.ply");
    for (const auto& c : parts[1].mesh.colors) ASSERT_EQ(c, (std::array<uint8_t, 3>{200, 10, 20}));
}

TEST(ClassMeshes, MajorityOfVerticesDecidesAndNamesStayDistinct)
{
    TriangleMesh mesh;
    mesh.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 0, 0}, {2, 1, 0}, {3, 0, 0}};
    mesh.labels = {3, 3, 5, 5, 7, 7, 7};
    // Vertex labels 3 3 5 | 3 5 5 | 3 5 7 | 3 5 7 | 7 7 7.
    mesh.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 3, 4}, {1, 2, 4}, {4, 5, 6}};
    ClassTable classes;
    classes.insert({3, "Chair", {1, 2, 3}}, "test");
    classes.insert({5, "chair", {4, 5, 6}}, "test");
    classes.insert({7, ".hidden", {7, 8, 9}}, "test");
    const std::vector<ClassMesh> parts = splitMeshByClass(mesh, classes);
    ASSERT_EQ(parts.size(), 3u);
    EXPECT_EQ(parts[0].label, 3);
    EXPECT_EQ(parts[0].mesh.triangles.size(), 3u);  // its own and the two with three labels (smallest)
    EXPECT_EQ(parts[0].fileName, "Chair.ply");
    EXPECT_EQ(parts[1].label, 5);
    EXPECT_EQ(parts[1].mesh.triangles.size(), 1u);
    EXPECT_EQ(parts[1].fileName, "chair_5.ply");  // not chair.ply beside Chair.ply
    EXPECT_EQ(parts[1].mesh.points.size(), 3u);
    EXPECT_EQ(parts[2].fileName, "_hidden.ply");
    mesh.labels.clear();
    EXPECT_THROW(splitMeshByClass(mesh, classes), InputError);
}

TEST(ClassMeshes, AFileWhereTheFolderShouldBeIsAnError)
{
    TempDir tmp;
    const auto file = tmp.path / "not-a-folder";
    { std::ofstream(file) << "x"; }
    const Scene scene = ballScene(9);
    for (const auto& dir : {file, file / "below"}) {
        try {
            exportClassMeshes(scene, dir);
            ADD_FAILURE() << "no error for " << dir;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
        }
    }
    Scene unlabelled = ballScene(9);
    unlabelled.label.reset();
    EXPECT_THROW(exportClassMeshes(unlabelled, tmp.path / "out"), InputError);
}
