// Hostile but realistic input (the hardening issue's sweep): every case is refused before the work
// starts, with exit status 1, a message naming the file or the option at fault, no "internal
// error", and the files it would have replaced left byte for byte as they were.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <type_traits>
#include <random>
#include <string>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

/// A small sequence, its volume, strokes, a labelled volume, a forest and a mesh, made once.
class CliHostile : public ::testing::Test {
protected:
    static fs::path dir;

    static void SetUpTestSuite()
    {
        dir = fs::temp_directory_path() / ("vdbpaint-hostile-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir / "folder");
        const std::vector<std::string> steps = {
            "sample -o seq --frames 8 --size 160x120",
            "fuse seq --labels --voxel 0.02 -o s.vdb",
            "simulate-strokes s.vdb --per-points 100 -o d.strokes",
            "label s.vdb --strokes d.strokes -o l.vdb",
            "train l.vdb -o m.forest --trees 2 --epochs 4 --per-class 100 --up 0,0,1",
            "export s.vdb --mesh mesh.ply",
        };
        for (const std::string& step : steps) ASSERT_EQ(runCli(dir, step, "setup").rc, 0) << step;
        fs::copy_file(dir / "s.vdb", dir / "out.vdb");
    }
    static void TearDownTestSuite() { fs::remove_all(dir); }

    /// Runs @a args, which must fail with exit 1 and a message holding @a mention, leaving each
    /// of @a kept (and out.vdb, the output of most cases) unchanged.
    static void expectRefused(const std::string& args, const std::string& mention, std::vector<std::string> kept = {})
    {
        SCOPED_TRACE(args);
        kept.push_back("out.vdb");
        std::vector<std::string> before;
        for (const std::string& f : kept) before.push_back(readText(dir / f));
        const CliResult r = runCli(dir, args, "refused");
        EXPECT_EQ(r.rc, 1) << r.all();
        EXPECT_NE(r.err.find(mention), std::string::npos) << "expected '" << mention << "' in: " << r.err;
        EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
        for (size_t i = 0; i < kept.size(); ++i) EXPECT_TRUE(readText(dir / kept[i]) == before[i]) << kept[i] << " changed";
    }

    /// s.vdb with @a change applied, saved as @a name.
    template<typename Change>
    static void writeChanged(const std::string& name, Change change)
    {
        Scene scene = Scene::load(dir / "s.vdb");
        change(scene);
        scene.save(dir / name);
    }
};

fs::path CliHostile::dir;

TEST_F(CliHostile, InvalidOptionsAreRefusedNamingTheOption)
{
    expectRefused("fuse seq -o out.vdb --trunc 0", "--trunc");
    expectRefused("fuse seq -o out.vdb --trunc=-0.1", "--trunc");
    expectRefused("fuse seq -o out.vdb --trunc 0.001 --voxel 0.02", "--trunc");
    expectRefused("fuse seq -o out.vdb --depth-scale 0", "--depth-scale");
    expectRefused("fuse seq -o out.vdb --threads=-1", "--threads");
    expectRefused("fuse seq -o out.vdb --voxel 1e-5", "--voxel");
    expectRefused("fuse seq -o out.vdb --voxel nan", "--voxel");
    expectRefused("accuracy s.vdb seq --stride 0", "--stride");
    expectRefused("label s.vdb --strokes d.strokes -o out.vdb --confidence nan", "--confidence");
    expectRefused("label s.vdb --strokes d.strokes -o out.vdb --theta-p inf", "--theta-p");
    expectRefused("import mesh.ply -o out.vdb --neighbours 1000000", "--neighbours");
    expectRefused("fuse seq -o out.vdb --max-memory 2X", "--max-memory");
    expectRefused("fuse seq -o out.vdb --into s.vdb --voxel 0.02", "--voxel");
    expectRefused("fuse seq -o out.vdb --into missing.vdb", "--into");
    expectRefused("fuse seq -o out.vdb --into s.vdb --track", "--into continues a scene at the sequence's own poses");
    expectRefused("import mesh.ply -o out.vdb --into s.vdb --voxel 0.02", "--voxel");
    expectRefused("bogus s.vdb", "'bogus' is not a vdbpaint command");
}

TEST_F(CliHostile, RangesArePrintedReadably)
{
    const CliResult r = runCli(dir, "fuse seq -o out.vdb --min-depth=-1", "range");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("--min-depth: must be >= 0"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("1797693"), std::string::npos) << r.err;
}

TEST_F(CliHostile, AnOutputThatIsAnInputIsRefusedAndTheInputKept)
{
    expectRefused("import mesh.ply -o mesh.ply", "mesh.ply", {"mesh.ply"});
    expectRefused("export s.vdb --vdb s.vdb", "s.vdb: is also an input", {"s.vdb"});
    expectRefused("export s.vdb --vdb ./s.vdb", "is also an input", {"s.vdb"});
    expectRefused("export s.vdb --vdb e.vdb --mesh e.vdb", "e.vdb");
    expectRefused("label s.vdb --strokes d.strokes -o d.strokes", "d.strokes", {"d.strokes"});
    expectRefused("predict s.vdb --model m.forest -o m.forest", "m.forest", {"m.forest"});
    expectRefused("train l.vdb -o l.vdb", "l.vdb", {"l.vdb"});
    expectRefused("simulate-strokes s.vdb -o l.vdb", "l.vdb", {"l.vdb"});
    expectRefused("fuse seq --into s.vdb -o s.vdb", "s.vdb: is also an input", {"s.vdb"});
    expectRefused("fuse seq -o seq/frame-000003.depth.png", "seq/frame-000003.depth.png", {"seq/frame-000003.depth.png"});
}

TEST_F(CliHostile, OutputPathsAreCheckedBeforeTheWork)
{
    expectRefused("fuse seq -o folder", "folder: is a folder");
    expectRefused("fuse seq -o missing/s.vdb", "folder missing does not exist");
    const CliResult r = runCli(dir, "fuse seq -o missing/s.vdb", "early");
    EXPECT_EQ(r.err.find("fusing"), std::string::npos) << "fused before checking the output: " << r.err;
    EXPECT_EQ(r.err.find("Success"), std::string::npos) << r.err;
}

TEST_F(CliHostile, ResourceBombsAreRefusedWithTheEstimate)
{
    expectRefused("fuse seq -o out.vdb --voxel 1e-4 --max-memory 1G", "--voxel");
    expectRefused("fuse seq -o out.vdb --trunc 50", "would need about");
    expectRefused("fuse seq -o out.vdb --trunc 1e9", "--trunc");
    expectRefused("label s.vdb --strokes d.strokes -o out.vdb --radius 5 --solver reference", "--radius");
    expectRefused("render s.vdb --pose seq/frame-000000.pose.txt --size 16384x16384 -o r.png --max-memory 1G", "--size");
    // Points spread over a kilometre at 2 mm: every point its own leaves.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> km(0.0f, 1000.0f);
    std::string ply = "ply\nformat ascii 1.0\nelement vertex 20000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (int i = 0; i < 20000; ++i) ply += std::to_string(km(rng)) + " " + std::to_string(km(rng)) + " " + std::to_string(km(rng)) + "\n";
    writeText(dir / "spread.ply", ply);
    expectRefused("import spread.ply -o out.vdb --voxel 0.002 --max-memory 1G", "--voxel");
    writeText(dir / "huge.strokes", "enclose 1 seq/frame-000000.pose.txt 100,100,80,60 100000x100000 1 1 50 1 50 50\n");
    expectRefused("label s.vdb --strokes huge.strokes -o out.vdb", "huge.strokes:1");
}

TEST_F(CliHostile, GarbageVolumesAreRefusedNamingFileAndGrid)
{
    writeChanged("nan.vdb", [](Scene& s) { s.sdf->tree().setValueOn(s.sdf->tree().cbeginLeaf()->origin(), std::nanf("")); });
    expectRefused("label nan.vdb --strokes d.strokes -o out.vdb", "nan.vdb: grid 'sdf'");
    expectRefused("export nan.vdb --vdb e.vdb", "nan.vdb: grid 'sdf'");
    const auto withTransform = [](openvdb::math::Transform::Ptr t) {
        return [t](Scene& s) {
            s.sdf->setTransform(t);
            s.weight->setTransform(t);
            s.color->setTransform(t);
            for (const auto& g : {s.gtLabel, s.gtInstance}) if (g) g->setTransform(t);
        };
    };
    auto rotated = openvdb::math::Transform::createLinearTransform(0.02);
    rotated->preRotate(0.3, openvdb::math::Z_AXIS);
    writeChanged("rotated.vdb", withTransform(rotated));
    expectRefused("label rotated.vdb --strokes d.strokes -o out.vdb", "rotated.vdb: grid 'sdf' has a rotated");
    openvdb::Mat4d mirror = openvdb::Mat4d::identity();
    mirror.preScale(openvdb::Vec3d(-0.02));
    writeChanged("mirrored.vdb", withTransform(openvdb::math::Transform::createLinearTransform(mirror)));
    expectRefused("accuracy mirrored.vdb seq", "mirrored.vdb: grid 'sdf' has a negative");
    writeChanged("mismatch.vdb", [](Scene& s) { s.weight->setTransform(openvdb::math::Transform::createLinearTransform(0.03)); });
    expectRefused("label mismatch.vdb --strokes d.strokes -o out.vdb", "mismatch.vdb: grid 'weight' has another transform");
    writeChanged("stray.vdb", [](Scene& s) {
        s.label = s.createLabelGrid("label");
        s.label->tree().setValueOn(s.sdf->tree().cbeginLeaf()->origin(), 77);
    });
    expectRefused("predict stray.vdb --model m.forest -o out.vdb", "stray.vdb: grid 'label'");
    const CliResult check = runCli(dir, "info stray.vdb --check", "check");
    EXPECT_EQ(check.rc, 1);
    EXPECT_NE(check.out.find("1 active voxels are classes missing from the class table"), std::string::npos) << check.out;
    EXPECT_EQ(runCli(dir, "info s.vdb --check", "good").rc, 0);
}

namespace {

/// Whether two trees hold the same leaves (origins, active masks, all values) and tiles.
template<typename GridT>
bool sameTree(const GridT& a, const GridT& b)
{
    if (a.tree().leafCount() != b.tree().leafCount() || a.activeVoxelCount() != b.activeVoxelCount() ||
        a.background() != b.background() || a.transform() != b.transform())
        return false;
    for (auto la = a.tree().cbeginLeaf(), lb = b.tree().cbeginLeaf(); la && lb; ++la, ++lb)
        if (la->origin() != lb->origin() || la->getValueMask() != lb->getValueMask() ||
            std::memcmp(la->buffer().data(), lb->buffer().data(), sizeof(typename GridT::ValueType) * GridT::TreeType::LeafNodeType::SIZE))
            return false;
    return true;
}

/// Whether @a b holds the grids of @a a, voxel for voxel.
bool sameGrids(const openvdb::GridPtrVec& a, const openvdb::GridPtrVec& b)
{
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i) {
        if (a[i]->getName() != b[i]->getName() || a[i]->type() != b[i]->type()) return false;
        const auto same = [&](auto* typed) {
            using GridT = std::remove_pointer_t<decltype(typed)>;
            return sameTree(static_cast<const GridT&>(*a[i]), static_cast<const GridT&>(*b[i]));
        };
        if (a[i]->isType<openvdb::FloatGrid>() ? !same((openvdb::FloatGrid*)nullptr)
            : a[i]->isType<openvdb::Vec3fGrid>() ? !same((openvdb::Vec3fGrid*)nullptr)
            : a[i]->isType<openvdb::Int32Grid>() ? !same((openvdb::Int32Grid*)nullptr)
            : !same((openvdb::Int64Grid*)nullptr))
            return false;
    }
    return true;
}

} // namespace

TEST_F(CliHostile, NoFlippedByteChangesAVolumeUnnoticed)
{
    const std::string good = readText(dir / "s.vdb");
    const openvdb::GridPtrVecPtr original = readVdb(dir / "s.vdb");
    int found = 0, tries = 0;
    for (size_t at = 64; at < good.size(); at += good.size() / 40, ++tries) {
        SCOPED_TRACE(at);
        std::string damaged = good;
        damaged[at] = char(damaged[at] ^ 0x10);
        writeText(dir / "flipped.vdb", damaged);
        try {
            openvdb::MetaMap::Ptr meta;
            const openvdb::GridPtrVecPtr grids = readVdb(dir / "flipped.vdb", &meta);
            if (!volumeProblems(*grids, *meta).empty()) ++found;
            else EXPECT_TRUE(sameGrids(*original, *grids)) << "a flip changed the grids and went unnoticed";
        } catch (const InputError&) {
            ++found;
        }
    }
    // The rest landed in bytes that change nothing read back (compression padding, unused masks).
    EXPECT_GE(found, tries * 3 / 4) << found << " of " << tries;
    RecordProperty("flips_found", std::to_string(found) + " of " + std::to_string(tries));
    std::string damaged = good;
    damaged[good.size() / 2] = char(damaged[good.size() / 2] ^ 0x10);
    writeText(dir / "flipped.vdb", damaged);
    const CliResult r = runCli(dir, "info flipped.vdb --check", "flipped");
    EXPECT_EQ(r.rc, 1) << r.all();
    EXPECT_NE((r.out + r.err).find("damaged"), std::string::npos) << r.all();
    EXPECT_NE(r.err.find("flipped.vdb"), std::string::npos) << r.err;
}

TEST_F(CliHostile, DamagedAndMismatchedFramesAreNamed)
{
    const fs::path seq = dir / "jpeg-seq";
    fs::copy(dir / "seq", seq);
    for (int i = 0; i < 8; ++i) {
        const fs::path png = seq / fmt::format("frame-{:06d}.color.png", i);
        cv::imwrite((seq / fmt::format("frame-{:06d}.color.jpg", i)).string(), cv::imread(png.string()));
        fs::remove(png);
    }
    const fs::path jpg = seq / "frame-000002.color.jpg";
    fs::resize_file(jpg, fs::file_size(jpg) / 2);
    expectRefused("fuse jpeg-seq -o out.vdb --strict", "frame-000002.color.jpg: truncated JPEG");
    const CliResult lenient = runCli(dir, "fuse jpeg-seq -o j.vdb", "lenient");
    EXPECT_EQ(lenient.rc, 0) << lenient.all();
    EXPECT_NE(lenient.out.find("(1 skipped)"), std::string::npos) << lenient.out;

    const fs::path resized = dir / "resized-seq";
    fs::copy(dir / "seq", resized);
    for (const char* kind : {"depth", "color"}) {
        const fs::path f = resized / fmt::format("frame-000004.{}.png", kind);
        cv::Mat image = cv::imread(f.string(), cv::IMREAD_UNCHANGED), half;
        cv::resize(image, half, cv::Size(80, 60), 0, 0, cv::INTER_NEAREST);
        cv::imwrite(f.string(), half);
    }
    expectRefused("fuse resized-seq -o out.vdb --strict", "frame-000004.depth.png: the depth image is 80x60");

    fs::remove(resized / "camera-intrinsics.txt");
    expectRefused("fuse resized-seq -o out.vdb", "principal point (320, 240) lies outside the 160x120");
}

TEST_F(CliHostile, AByteOrderMarkIsIgnored)
{
    writeText(dir / "bom-classes.txt", "\xEF\xBB\xBF" + readText(dir / "seq" / "classes.txt"));
    const CliResult r = runCli(dir, "label s.vdb --classes bom-classes.txt --strokes d.strokes -o bom.vdb", "bom");
    EXPECT_EQ(r.rc, 0) << r.all();
}
