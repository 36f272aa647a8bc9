// The main job (python_free_scripts/main-job.sh, which run.sh runs after building): the whole
// pipeline on the built-in room, its accuracies and its outputs.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <regex>
#include <set>
#include <string>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The overall accuracy printed on the main job's line starting with @a what, or -1.
double overallAccuracy(const std::string& out, const std::string& what)
{
    std::smatch m;
    if (!std::regex_search(out, m, std::regex(what + ".*overall ([0-9.]+)"))) return -1.0;
    return std::stod(m[1]);
}

std::set<int32_t> labelsOfGrid(const fs::path& file, const std::string& name)
{
    std::set<int32_t> ids;
    const openvdb::GridPtrVecPtr grids = readVdb(file);
    for (const openvdb::GridBase::Ptr& g : *grids)
        if (g->getName() == name)
            for (auto it = openvdb::gridPtrCast<openvdb::Int32Grid>(g)->cbeginValueOn(); it; ++it) ids.insert(*it);
    return ids;
}

size_t gridsNamed(const fs::path& file, const std::string& prefix)
{
    size_t n = 0;
    const openvdb::GridPtrVecPtr grids = readVdb(file);
    for (const openvdb::GridBase::Ptr& g : *grids) n += g->getName().rfind(prefix, 0) == 0;
    return n;
}

} // namespace

TEST(MainJob, LabelsTheRoomAndItsSecondRenderingAndWritesEveryOutput)
{
    TempDir tmp;
    const fs::path out = tmp.path / "out";
    const std::string cmd = "bash " + quote(sourceDir() / "python_free_scripts" / "main-job.sh") + " " + quote(cliPath()) +
                            " " + quote(out) + " >" + quote(tmp.path / "stdout.txt") + " 2>&1";
    const int rc = run(cmd);
    const std::string printed = readText(tmp.path / "stdout.txt");
    ASSERT_EQ(rc, 0) << printed;

    const double propagation = overallAccuracy(printed, "accuracy of the propagated dabs");
    const double prediction = overallAccuracy(printed, "accuracy of the forest");
    EXPECT_GE(propagation, 0.90) << printed;
    EXPECT_GE(prediction, 0.95) << printed;

    EXPECT_GE(labelsOfGrid(out / "room-labelled-dcc.vdb", "label").size(), 5u);
    EXPECT_GE(gridsNamed(out / "room-labelled-dcc.vdb", "prob_"), 5u);
    const ScanData mesh = readPly(out / "room-labelled-mesh.ply");
    EXPECT_GT(mesh.triangles.size(), 10000u);
    EXPECT_GE(std::set<int32_t>(mesh.labels.begin(), mesh.labels.end()).size(), 5u);
    const cv::Mat labels = cv::imread((out / "room-labels.png").string()), color = cv::imread((out / "room-color.png").string());
    ASSERT_FALSE(labels.empty());
    ASSERT_FALSE(color.empty());
    EXPECT_EQ(labels.size(), color.size());
    EXPECT_FALSE(cv::imread((out / "room2-labels.png").string()).empty());
}
