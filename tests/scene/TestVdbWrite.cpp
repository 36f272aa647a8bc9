// A VDB write that fails part way (full disk, file-size limit) is an error, and the file it was
// to replace stays as it was.
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Files may grow to at most @a bytes while this lives. SIGXFSZ is ignored meanwhile, so a write
/// past the limit fails (EFBIG) as on a full disk, instead of killing the process.
class FileSizeLimit {
public:
    explicit FileSizeLimit(rlim_t bytes)
    {
        getrlimit(RLIMIT_FSIZE, &mOld);
        mOldHandler = std::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{bytes, mOld.rlim_max};
        setrlimit(RLIMIT_FSIZE, &limit);
    }
    ~FileSizeLimit()
    {
        setrlimit(RLIMIT_FSIZE, &mOld);
        std::signal(SIGXFSZ, mOldHandler);
    }

private:
    rlimit mOld{};
    void (*mOldHandler)(int) = nullptr;
};

/// A scene with @a voxels active sdf voxels along a line, each with its own value (so that
/// compression cannot shrink it much).
Scene lineScene(int voxels)
{
    Scene scene(0.01, 0.04);
    auto acc = scene.sdf->getAccessor();
    for (int i = 0; i < voxels; ++i) acc.setValue(openvdb::Coord(i % 97, (i / 97) % 89, i / (97 * 89)), 0.001f * float(i % 31));
    return scene;
}

std::string bytesOf(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

size_t filesIn(const std::filesystem::path& dir)
{
    size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
    return n;
}

} // namespace

TEST(VdbWrite, AWriteBeyondTheFileSizeLimitFailsAndKeepsThePreviousFile)
{
    TempDir tmp;
    const auto file = tmp.path / "scene.vdb";
    lineScene(10).save(file);
    const std::string before = bytesOf(file);
    const Scene big = lineScene(200000);
    try {
        FileSizeLimit limit(64 * 1024);
        big.save(file);
        FAIL() << "a save past the file-size limit succeeded";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("scene.vdb"), std::string::npos) << e.what();
    }
    EXPECT_EQ(bytesOf(file), before);
    EXPECT_EQ(filesIn(tmp.path), 1u) << "the temporary file was left behind";
    EXPECT_EQ(Scene::load(file).activeVoxelCount(), 10u);
}

TEST(VdbWrite, TheSameSceneSavedWithinTheLimitLoadsBack)
{
    TempDir tmp;
    const auto file = tmp.path / "scene.vdb";
    const Scene big = lineScene(200000);
    {
        FileSizeLimit limit(64 * 1024 * 1024);
        big.save(file);
    }
    EXPECT_EQ(Scene::load(file).activeVoxelCount(), 200000u);
}
