#include "../fusion/AnalyticFrames.h"
#include "../TestData.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {
std::string readAll(const std::filesystem::path& p)
{
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}
void expectInputErrorNaming(const std::function<void()>& f, const std::string& name)
{
    try {
        f();
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
}
} // namespace

TEST(Scene, SaveLoadRoundTrip)
{
    TempDir tmp;
    Scene scene(0.01, 0.04);
    TsdfIntegrator(scene, FusionParams{}).integrate(renderFrame(testCamera(), Pose::Identity(), planeHit({0, 0, 1}, 1.0)));
    scene.save(tmp.path / "s.vdb");
    const Scene back = Scene::load(tmp.path / "s.vdb");
    EXPECT_DOUBLE_EQ(back.voxelSize(), 0.01);
    EXPECT_DOUBLE_EQ(back.truncation(), 0.04);
    EXPECT_EQ(back.activeVoxelCount(), scene.activeVoxelCount());
    EXPECT_EQ(back.color->activeVoxelCount(), scene.color->activeVoxelCount());
    EXPECT_EQ(back.sdf->getGridClass(), openvdb::GRID_LEVEL_SET);
    // no temporary left behind
    for (const auto& e : std::filesystem::directory_iterator(tmp.path)) EXPECT_EQ(e.path().filename(), "s.vdb");
}

TEST(Scene, LoadRejectsMissingForeignAndDamagedFiles)
{
    TempDir tmp;
    expectInputErrorNaming([&] { Scene::load(tmp.path / "nope.vdb"); }, "nope.vdb");
    std::ofstream(tmp.path / "text.vdb") << "hello, not a volume";
    expectInputErrorNaming([&] { Scene::load(tmp.path / "text.vdb"); }, "text.vdb");
    Scene scene(0.01, 0.04);
    TsdfIntegrator(scene, FusionParams{}).integrate(renderFrame(testCamera(), Pose::Identity(), planeHit({0, 0, 1}, 1.0)));
    scene.save(tmp.path / "good.vdb");
    const std::string bytes = readAll(tmp.path / "good.vdb");
    std::ofstream(tmp.path / "cut.vdb", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    expectInputErrorNaming([&] { Scene::load(tmp.path / "cut.vdb"); }, "cut.vdb");
    // A valid VDB without an "sdf" grid is not a scene.
    auto g = openvdb::FloatGrid::create();
    g->setName("density");
    writeVdbAtomically(tmp.path / "fog.vdb", {g}, openvdb::MetaMap());
    expectInputErrorNaming([&] { Scene::load(tmp.path / "fog.vdb"); }, "fog.vdb");
}

TEST(AtomicFile, FailedWriteKeepsTheOldFile)
{
    TempDir tmp;
    const auto file = tmp.path / "out.txt";
    writeFileAtomically(file, [](std::ostream& o) { o << "old"; });
    EXPECT_THROW(writeFileAtomically(file, [](std::ostream& o) {
                     o << "half";
                     throw InputError("interrupted");
                 }),
                 InputError);
    EXPECT_EQ(readAll(file), "old");
    size_t n = 0;
    for (auto& e : std::filesystem::directory_iterator(tmp.path)) n += e.is_regular_file();
    EXPECT_EQ(n, 1u);
    expectInputErrorNaming([&] { writeFileAtomically(tmp.path / "no" / "dir.txt", [](std::ostream&) {}); }, "dir.txt");
}
