// A scene moved by a translation (any VDB Houdini writes, ours moved and saved back) or by half a
// voxel (cell-centred grids) labels, renders, trains, predicts and exports as the original does,
// seen from a correspondingly moved camera.
#include "../CliRunner.h"

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/scene/Scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <fstream>
#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// Copies the scene file @a from to @a to with every grid's transform translated by @a offset metres.
void writeTranslated(const fs::path& from, const fs::path& to, const openvdb::Vec3d& offset)
{
    openvdb::MetaMap::Ptr meta;
    const openvdb::GridPtrVecPtr grids = readVdb(from, &meta);
    const openvdb::math::Transform::Ptr moved = (*grids)[0]->transform().copy();
    moved->postTranslate(offset);
    for (const openvdb::GridBase::Ptr& g : *grids) g->setTransform(moved);
    meta->removeMeta("vdbpaint_checksum"); // as a DCC tool's save drops it: the grids were moved
    writeVdbAtomically(to, *grids, *meta);
}

Pose readPose(const fs::path& file)
{
    std::ifstream in(file);
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) in >> m(r, c);
    Pose p;
    p.matrix() = m;
    return p;
}

void writePose(const fs::path& file, const Pose& pose)
{
    std::ofstream out(file);
    out.precision(17);
    out << pose.matrix() << "\n";
}

/// The strokes of @a from (paint and solve lines), every point moved by @a offset.
void writeTranslatedStrokes(const fs::path& from, const fs::path& to, const ClassTable& classes, const Eigen::Vector3d& offset)
{
    std::ofstream out(to);
    for (Stroke s : readStrokeFile(from, classes)) {
        for (Eigen::Vector3d& p : s.points) p += offset;
        out << formatStroke(s) << "\n";
    }
}

openvdb::GridBase::Ptr gridNamed(const fs::path& file, const std::string& name)
{
    const openvdb::GridPtrVecPtr grids = readVdb(file);
    for (const openvdb::GridBase::Ptr& g : *grids)
        if (g->getName() == name) return g;
    ADD_FAILURE() << file << " has no grid " << name;
    return openvdb::FloatGrid::create();
}

/// Active voxels where the two Int32 grids differ (either side's topology).
size_t differingVoxels(const openvdb::Int32Grid& a, const openvdb::Int32Grid& b)
{
    size_t differ = 0;
    auto accB = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it) differ += accB.getValue(it.getCoord()) != *it;
    auto accA = a.getConstAccessor();
    for (auto it = b.cbeginValueOn(); it; ++it) differ += !accA.isValueOn(it.getCoord());
    return differ;
}

/// Largest |a - b| over the active voxels of float grids with the same topology (infinity if not).
float largestDifference(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b)
{
    if (a.activeVoxelCount() != b.activeVoxelCount()) return std::numeric_limits<float>::infinity();
    float worst = 0.0f;
    auto accB = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it) {
        float v;
        if (!accB.probeValue(it.getCoord(), v)) return std::numeric_limits<float>::infinity();
        worst = std::max(worst, std::abs(v - *it));
    }
    return worst;
}

/// The sdf of @a grown has more voxels than @a before's, and that of @a moved (whose transform
/// starts at @a offset) is the same, voxel for voxel: in @a dir, the files of fusion or import into
/// a scene and into the same scene moved.
void expectSameGrowth(const fs::path& dir, const std::string& before, const std::string& grown, const std::string& moved,
                      const openvdb::Vec3d& offset)
{
    const auto a = openvdb::gridPtrCast<openvdb::FloatGrid>(gridNamed(dir / grown, "sdf"));
    const auto b = openvdb::gridPtrCast<openvdb::FloatGrid>(gridNamed(dir / moved, "sdf"));
    ASSERT_TRUE(a && b);
    EXPECT_GT(a->activeVoxelCount(), gridNamed(dir / before, "sdf")->activeVoxelCount()) << grown << " added no voxel to " << before;
    EXPECT_LT(largestDifference(*a, *b), 1e-4f) << moved << " is not " << grown << " moved, voxel for voxel";
    EXPECT_TRUE(b->transform().indexToWorld(openvdb::Vec3d(0)).eq(offset, 1e-9));
}

/// Share of pixels that differ by more than @a tolerance in any channel.
double differingPixels(const fs::path& a, const fs::path& b, int tolerance)
{
    const cv::Mat ia = cv::imread(a.string()), ib = cv::imread(b.string());
    EXPECT_FALSE(ia.empty()) << a;
    EXPECT_EQ(ia.size(), ib.size()) << b;
    if (ia.empty() || ia.size() != ib.size()) return 1.0;
    cv::Mat diff;
    cv::absdiff(ia, ib, diff);
    cv::Mat worst = diff.reshape(1, int(diff.total())), perPixel;
    cv::reduce(worst, perPixel, 1, cv::REDUCE_MAX);
    return double(cv::countNonZero(perPixel > tolerance)) / double(perPixel.total());
}

/// Copies sequence folder @a from to @a to with every camera pose moved by @a offset metres.
void writeTranslatedSequence(const fs::path& from, const fs::path& to, const Eigen::Vector3d& offset)
{
    fs::copy(from, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    for (const auto& entry : fs::directory_iterator(to)) {
        const std::string name = entry.path().filename().string();
        if (name.size() < 9 || name.compare(name.size() - 9, 9, ".pose.txt") != 0) continue;
        Pose pose = readPose(entry.path());
        pose.pretranslate(offset);
        writePose(entry.path(), pose);
    }
}

/// An ascii PLY of a 0.6 m square of points about 1 cm apart at height 0.5 m, normals up, moved by
/// @a offset. No point lies a whole or half number of voxels from a voxel centre: a patch's reach
/// ends at 2.5 voxels, and a voxel exactly there would be in or out by rounding.
void writePlanePly(const fs::path& file, const Eigen::Vector3d& offset)
{
    std::ofstream out(file);
    out.precision(17);
    out << "ply\nformat ascii 1.0\nelement vertex " << 61 * 61
        << "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
           "end_header\n";
    for (int i = 0; i <= 60; ++i)
        for (int j = 0; j <= 60; ++j) {
            const Eigen::Vector3d p = Eigen::Vector3d(-0.2963 + 0.0101 * i, -0.3029 + 0.0099 * j, 0.5071) + offset;
            out << float(p.x()) << " " << float(p.y()) << " " << float(p.z()) << " 0 0 1\n";
        }
}

/// Runs `vdbpaint ARGS` in @a dir; false (and a failure showing its output) when it fails.
bool runs(const fs::path& dir, const std::string& args, const std::string& tag)
{
    const CliResult r = runCli(dir, args, tag);
    if (r.rc != 0) ADD_FAILURE() << "vdbpaint " << args << ": exit " << r.rc << "\n" << r.all();
    return r.rc == 0;
}

} // namespace

class TranslatedScene : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        dir = std::make_unique<SuiteDir>();
        ASSERT_TRUE(runs(dir->path, "sample -o room --frames 8 --size 160x120", "sample"));
        ASSERT_TRUE(runs(dir->path, "fuse room --labels --voxel 0.04 -o a.vdb", "fuse"));
        ASSERT_TRUE(runs(dir->path, "simulate-strokes a.vdb --per-points 200 --radius 0.1 --seed 1 -o a.strokes", "strokes"));
        ASSERT_TRUE(runs(dir->path, "label a.vdb --strokes a.strokes -o la.vdb", "label"));
        ASSERT_TRUE(runs(dir->path, "train la.vdb --seed 1 --per-class 50 --trees 4 -o a.forest", "train"));
        ASSERT_TRUE(runs(dir->path, "predict a.vdb --model a.forest -o pa.vdb", "predict"));
        ASSERT_TRUE(runs(dir->path, "export la.vdb --vdb ea.vdb --mesh ma.ply", "export"));
        ASSERT_TRUE(runs(dir->path, "render la.vdb --pose room/frame-000003.pose.txt --size 160x120 -o ca.png --labels ka.png",
                         "render"));
        ASSERT_TRUE(runs(dir->path, "fuse room --frames 0:4 --voxel 0.04 -o first.vdb", "fuse-first"));
        ASSERT_TRUE(runs(dir->path, "fuse room --frames 4:8 --into first.vdb -o ca.vdb", "fuse-into"));
        writePlanePly(dir->path / "plane.ply", Eigen::Vector3d::Zero());
        ASSERT_TRUE(runs(dir->path, "import plane.ply --into la.vdb -o ia.vdb", "import-into"));
    }
    static void TearDownTestSuite() { dir.reset(); }

    /// Runs the original's pipeline on a.vdb moved by @a offset and compares each output.
    void expectSameAsTheOriginal(const openvdb::Vec3d& offset);

    /// One folder for the suite's tests, which share the original's outputs.
    struct SuiteDir {
        fs::path path = fs::temp_directory_path() / ("vdbpaint-test-translated-" + std::to_string(::getpid()));
        SuiteDir() { fs::create_directories(path); }
        ~SuiteDir() { fs::remove_all(path); }
    };
    static std::unique_ptr<SuiteDir> dir;
};
std::unique_ptr<TranslatedScene::SuiteDir> TranslatedScene::dir;

void TranslatedScene::expectSameAsTheOriginal(const openvdb::Vec3d& offset)
{
    const fs::path& d = dir->path;
    const Eigen::Vector3d shift(offset.x(), offset.y(), offset.z());
    writeTranslated(d / "a.vdb", d / "b.vdb", offset);
    const Scene a = Scene::load(d / "a.vdb");
    writeTranslatedStrokes(d / "a.strokes", d / "b.strokes", a.classes, shift);
    Pose pose = readPose(d / "room/frame-000003.pose.txt");
    pose.pretranslate(shift);
    writePose(d / "b.pose.txt", pose);

    ASSERT_TRUE(runs(d, "label b.vdb --strokes b.strokes -o lb.vdb", "label-b"));
    const auto la = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "la.vdb", "label"));
    const auto lb = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "lb.vdb", "label"));
    ASSERT_TRUE(la && lb);
    EXPECT_GT(la->activeVoxelCount(), 1000u);
    EXPECT_EQ(differingVoxels(*la, *lb), 0u) << "labels differ voxel for voxel";
    EXPECT_TRUE(lb->transform().indexToWorld(openvdb::Vec3d(0)).eq(offset, 1e-9)) << "the label grid keeps the transform";

    ASSERT_TRUE(runs(d, "render lb.vdb --pose b.pose.txt --size 160x120 -o cb.png --labels kb.png", "render-b"));
    EXPECT_LT(differingPixels(d / "ca.png", d / "cb.png", 8), 0.01);
    EXPECT_LT(differingPixels(d / "ka.png", d / "kb.png", 8), 0.01);

    ASSERT_TRUE(runs(d, "predict b.vdb --model a.forest -o pb.vdb", "predict-b"));
    const auto pa = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "pa.vdb", "forest_label"));
    const auto pb = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "pb.vdb", "forest_label"));
    ASSERT_TRUE(pa && pb);
    // Not voxel for voxel: the floor height, a float, rounds differently once moved, and voxels whose
    // height lies on a split's threshold go the other way (0.4-0.6 % of them).
    EXPECT_LT(double(differingVoxels(*pa, *pb)), 0.01 * double(pa->activeVoxelCount())) << "the forest sees the same features";

    // Fusion continuing the moved scene from the moved cameras makes the moved continuation.
    writeTranslated(d / "first.vdb", d / "first-b.vdb", offset);
    writeTranslatedSequence(d / "room", d / "room-b", shift);
    ASSERT_TRUE(runs(d, "fuse room-b --frames 4:8 --into first-b.vdb -o cb.vdb", "fuse-into-b"));
    expectSameGrowth(d, "first.vdb", "ca.vdb", "cb.vdb", offset);

    // A scan imported into the moved scene, itself moved, makes the moved merge; labels are kept.
    writePlanePly(d / "plane-b.ply", shift);
    ASSERT_TRUE(runs(d, "import plane-b.ply --into lb.vdb -o ib.vdb", "import-into-b"));
    expectSameGrowth(d, "la.vdb", "ia.vdb", "ib.vdb", offset);
    const auto kept = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "ib.vdb", "label"));
    ASSERT_TRUE(kept);
    EXPECT_EQ(differingVoxels(*lb, *kept), 0u) << "importing into a labelled scene keeps its labels";

    ASSERT_TRUE(runs(d, "export lb.vdb --vdb eb.vdb --mesh mb.ply", "export-b"));
    const auto sa = openvdb::gridPtrCast<openvdb::FloatGrid>(gridNamed(d / "ea.vdb", "surface"));
    const auto sb = openvdb::gridPtrCast<openvdb::FloatGrid>(gridNamed(d / "eb.vdb", "surface"));
    ASSERT_TRUE(sa && sb);
    EXPECT_LT(largestDifference(*sa, *sb), 1e-3f) << "the exported surface is the same, voxel for voxel, to a fortieth of a voxel";
    EXPECT_TRUE(sb->transform().indexToWorld(openvdb::Vec3d(0)).eq(offset, 1e-9));
    const auto ea = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "ea.vdb", "label"));
    const auto eb = openvdb::gridPtrCast<openvdb::Int32Grid>(gridNamed(d / "eb.vdb", "label"));
    ASSERT_TRUE(ea && eb);
    EXPECT_EQ(differingVoxels(*ea, *eb), 0u);
}

TEST_F(TranslatedScene, AMovedSceneLabelsRendersPredictsAndExportsAsTheOriginal)
{
    expectSameAsTheOriginal(openvdb::Vec3d(1.0, -0.37, 0.253));
}

TEST_F(TranslatedScene, ACellCentredSceneLabelsRendersPredictsAndExportsAsTheOriginal)
{
    expectSameAsTheOriginal(openvdb::Vec3d(0.02, 0.02, 0.02)); // half of the 4 cm voxel
}
