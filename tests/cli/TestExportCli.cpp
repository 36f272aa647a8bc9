// End-to-end tests of `vdbpaint export --mesh-per-class`.
#include "../CliRunner.h"
#include "../TestData.h"
#include "../label/LabelFixtures.h"

#include "vdbpaint/io/PlyFile.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The two-colour plane, its left half labelled red (1), its right half blue (2); and, without
/// labels, unlabelled.vdb.
void writeScenes(const fs::path& dir)
{
    Scene scene = twoColourPlane();
    scene.save(dir / "unlabelled.vdb");
    scene.label = scene.createLabelGrid("label");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it)
        scene.label->tree().setValueOn(it.getCoord(), it.getCoord().x() < 0 ? 1 : 2);
    scene.save(dir / "labelled.vdb");
}

} // namespace

TEST(ExportCli, MeshPerClassWritesOnePlyPerClass)
{
    TempDir tmp;
    writeScenes(tmp.path);
    const CliResult r = runCli(tmp.path, "export labelled.vdb --mesh-per-class objects --mesh-color label");
    ASSERT_EQ(r.rc, 0) << r.all();
    EXPECT_NE(r.out.find("red.ply ("), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("blue.ply ("), std::string::npos) << r.out;
    for (const char* name : {"red.ply", "blue.ply"}) {
        const ScanData mesh = readPly(tmp.path / "objects" / name);
        ASSERT_GT(mesh.triangles.size(), 100u) << name;
        // The label border is at x = -0.005 (a vertex takes its nearest voxel's label); a triangle
        // across it belongs to one side, so a side's mesh reaches at most two voxels beyond.
        const float side = std::string(name) == "red.ply" ? -1.0f : 1.0f;
        size_t inside = 0;
        for (const auto& p : mesh.points) {
            ASSERT_GT(side * (p.x() + 0.005f), -0.02f) << name << " " << p.x();
            inside += side * (p.x() + 0.005f) > 0.0f;
        }
        EXPECT_GT(inside, mesh.points.size() * 9 / 10) << name;
    }
    EXPECT_FALSE(fs::exists(tmp.path / "objects" / "unlabelled.ply")) << "every triangle is labelled";
    for (const auto& entry : fs::directory_iterator(tmp.path / "objects"))
        EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(ExportCli, MeshPerClassRefusesAFileAndAnUnlabelledScene)
{
    TempDir tmp;
    writeScenes(tmp.path);
    writeText(tmp.path / "notes.txt", "a file");
    CliResult r = runCli(tmp.path, "export labelled.vdb --mesh-per-class notes.txt", "file");
    EXPECT_EQ(r.rc, 1) << r.all();
    EXPECT_NE(r.err.find("notes.txt: is a file"), std::string::npos) << r.all();
    r = runCli(tmp.path, "export labelled.vdb --mesh-per-class notes.txt/objects", "below");
    EXPECT_EQ(r.rc, 1) << r.all();
    EXPECT_NE(r.err.find("notes.txt/objects"), std::string::npos) << r.all();
    r = runCli(tmp.path, "export unlabelled.vdb --mesh-per-class objects", "unlabelled");
    EXPECT_EQ(r.rc, 1) << r.all();
    EXPECT_NE(r.err.find("unlabelled.vdb: --mesh-per-class needs a label grid"), std::string::npos) << r.all();
}
