// importScan: analytic planes, spheres and meshes (where the surface must be, which side is
// positive), the ground-truth vote, determinism, and ScanNet scene0000_00 through the library and
// the `vdbpaint import` command.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/ScanImport.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

constexpr double kVoxel = 0.02;

ImportParams params(double voxel = kVoxel)
{
    ImportParams p;
    p.voxelSize = voxel;
    p.truncation = 4 * voxel;
    return p;
}

/// The signed distance at a world point, trilinear over the 8 voxels around it.
double sdfAt(const Scene& scene, const Eigen::Vector3d& x)
{
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*scene.sdf);
    return sampler.wsSample(openvdb::Vec3d(x.x(), x.y(), x.z()));
}

/// True when the 8 voxels around @a x are all observed.
bool inBand(const Scene& scene, const Eigen::Vector3d& x)
{
    const openvdb::Vec3d i = scene.transform()->worldToIndex(openvdb::Vec3d(x.x(), x.y(), x.z()));
    const openvdb::Coord lo(int(std::floor(i.x())), int(std::floor(i.y())), int(std::floor(i.z())));
    auto acc = scene.sdf->getConstAccessor();
    for (int c = 0; c < 8; ++c)
        if (!acc.isValueOn(lo.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1))) return false;
    return true;
}

/// Where the sampled distance crosses zero on the segment a-b (bisection; the ends must differ in sign).
Eigen::Vector3d zeroCrossing(const Scene& scene, Eigen::Vector3d a, Eigen::Vector3d b)
{
    const bool aPositive = sdfAt(scene, a) > 0;
    for (int i = 0; i < 40; ++i) {
        const Eigen::Vector3d m = 0.5 * (a + b);
        ((sdfAt(scene, m) > 0) == aPositive ? a : b) = m;
    }
    return 0.5 * (a + b);
}

/// Points on a plane through @a c with normal @a n, @a spacing apart over a square of side @a side.
ScanData planeCloud(const Eigen::Vector3d& c, const Eigen::Vector3d& n, double side, double spacing)
{
    const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u).normalized();
    ScanData s;
    const int k = int(side / spacing);
    for (int i = -k / 2; i <= k / 2; ++i)
        for (int j = -k / 2; j <= k / 2; ++j) s.points.push_back((c + spacing * (i * u + j * v)).cast<float>());
    return s;
}

/// About @a n points evenly over a sphere (Fibonacci lattice).
ScanData sphereCloud(const Eigen::Vector3d& centre, double r, int n)
{
    ScanData s;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), phi = golden * i;
        const Eigen::Vector3d d(rho * std::cos(phi), rho * std::sin(phi), z);
        s.points.push_back((centre + r * d).cast<float>());
        s.colors.push_back(Eigen::Vector3f(float(0.5 + 0.5 * d.x()), 0.25f, float(0.5 + 0.5 * d.z())));
    }
    return s;
}

std::vector<Eigen::Vector3d> randomDirections(int n, unsigned seed)
{
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < n; ++i) out.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
    return out;
}


fs::path scanNetPly() { return sharedData() / "scannet-scene0000" / "scene0000_00.labels.ply"; }

} // namespace

TEST(ScanImport, TiltedPlaneCloudGivesTheExactDistanceOnTheViewpointSide)
{
    const Eigen::Vector3d c(0.013, -0.007, 0.511), n = Eigen::Vector3d(1, 2, 6).normalized();
    ScanData scan = planeCloud(c, n, 0.8, 0.01);
    ImportParams p = params();
    p.viewpoint = c + 1.0 * n;
    const Scene scene = importScan(scan, p);
    EXPECT_EQ(scene.sdf->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_FLOAT_EQ(scene.sdf->background(), float(p.truncation));
    EXPECT_EQ(scene.weight->activeVoxelCount(), scene.activeVoxelCount());
    EXPECT_EQ(scene.color->activeVoxelCount(), 0u) << "no colours in the scan";
    EXPECT_FALSE(scene.gtLabel);
    EXPECT_FALSE(scene.gtInstance);

    // Every observed voxel lies in the band, and away from the edges holds the signed distance.
    size_t interior = 0;
    double worst = 0;
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d w = scene.transform()->indexToWorld(it.getCoord());
        const Eigen::Vector3d x(w.x(), w.y(), w.z());
        const double s = n.dot(x - c);
        ASSERT_LE(std::abs(s), p.truncation + 1e-6);
        if ((x - c - s * n).norm() < 0.3) {
            ++interior;
            worst = std::max(worst, std::abs(double(*it) - s));
        }
    }
    EXPECT_GT(interior, 4000u);
    EXPECT_LT(worst, 0.05 * kVoxel);

    for (const Eigen::Vector3d& d : randomDirections(200, 1)) {
        const Eigen::Vector3d on = c + 0.3 * (d - d.dot(n) * n); // a point of the plane
        ASSERT_TRUE(inBand(scene, on));
        EXPECT_GT(sdfAt(scene, on + 2 * kVoxel * n), 0.0) << "positive on the viewpoint side";
        EXPECT_LT(sdfAt(scene, on - 2 * kVoxel * n), 0.0);
        const Eigen::Vector3d zero = zeroCrossing(scene, on - 2 * kVoxel * n, on + 2 * kVoxel * n);
        EXPECT_LT((zero - on).norm(), 0.5 * kVoxel);
    }

    // Seen from the other side, the signs flip.
    p.viewpoint = c - 1.0 * n;
    const Scene flipped = importScan(scan, p);
    EXPECT_LT(sdfAt(flipped, c + 2 * kVoxel * n), 0.0);
    EXPECT_GT(sdfAt(flipped, c - 2 * kVoxel * n), 0.0);
}

TEST(ScanImport, SphereCloudZeroCrossingIsWithinHalfAVoxel)
{
    const Eigen::Vector3d centre(0.1, 0.2, 0.3);
    const double r = 0.25;
    const ScanData scan = sphereCloud(centre, r, 8000); // about 1 cm apart
    // Default viewpoint: the bounding box centre, here the sphere's centre, so the normals point
    // inwards and the inside is positive.
    const Scene scene = importScan(scan, params());
    EXPECT_GT(scene.color->activeVoxelCount(), 0u);
    EXPECT_EQ(scene.color->activeVoxelCount(), scene.activeVoxelCount());
    double worst = 0;
    for (const Eigen::Vector3d& d : randomDirections(500, 2)) {
        const Eigen::Vector3d inner = centre + (r - 2 * kVoxel) * d, outer = centre + (r + 2 * kVoxel) * d;
        ASSERT_GT(sdfAt(scene, inner), 0.0);
        ASSERT_LT(sdfAt(scene, outer), 0.0);
        worst = std::max(worst, std::abs((zeroCrossing(scene, inner, outer) - centre).norm() - r));
    }
    EXPECT_LT(worst, 0.5 * kVoxel);

    // Outward normals from the file win over the viewpoint: the outside is positive.
    ScanData withNormals = scan;
    for (const Eigen::Vector3f& p : scan.points) withNormals.normals.push_back(p - centre.cast<float>());
    const Scene outward = importScan(withNormals, params());
    EXPECT_LT(sdfAt(outward, centre + (r - 2 * kVoxel) * Eigen::Vector3d::UnitX()), 0.0);
    EXPECT_GT(sdfAt(outward, centre + (r + 2 * kVoxel) * Eigen::Vector3d::UnitX()), 0.0);
    // Colour follows the points: +x is redder than -x.
    const auto colorAt = [&](const Eigen::Vector3d& x) {
        const openvdb::Coord ijk = scene.transform()->worldToIndexCellCentered(openvdb::Vec3d(x.x(), x.y(), x.z()));
        return scene.color->getConstAccessor().getValue(ijk);
    };
    EXPECT_GT(colorAt(centre + r * Eigen::Vector3d::UnitX())[0], 0.9f);
    EXPECT_LT(colorAt(centre - r * Eigen::Vector3d::UnitX())[0], 0.1f);
}

// Two triangles far larger than a voxel: without sampling their insides only the 4 corners would
// be observed.
TEST(ScanImport, LargeMeshTrianglesAreCoveredWithNormalsFromTheirWinding)
{
    ScanData mesh;
    const float z = 0.3f;
    mesh.points = {{0, 0, z}, {1, 0, z}, {1, 1, z}, {0, 1, z}};
    mesh.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    mesh.labels = {1, 1, 2, 2};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}}; // counter-clockwise seen from +z
    ImportParams p = params();
    p.viewpoint = Eigen::Vector3d(0.5, 0.5, -5); // ignored: the faces give the normals
    const Scene scene = importScan(mesh, p);
    const int k = int(std::lround(z / kVoxel));
    auto sdf = scene.sdf->getConstAccessor();
    auto gt = scene.gtLabel->getConstAccessor();
    size_t plane = 0, labelled = 0;
    for (int i = 1; i < 50; ++i)
        for (int j = 1; j < 50; ++j) {
            ++plane;
            for (int dk = -3; dk <= 3; ++dk) {
                const openvdb::Coord ijk(i, j, k + dk);
                ASSERT_TRUE(sdf.isValueOn(ijk)) << ijk;
                EXPECT_NEAR(sdf.getValue(ijk), (k + dk) * kVoxel - z, 0.05 * kVoxel) << ijk;
            }
            labelled += gt.getValue(openvdb::Coord(i, j, k)) > 0;
        }
    EXPECT_EQ(labelled, plane);
    EXPECT_EQ(gt.getValue(openvdb::Coord(2, 2, k)), 1);
    EXPECT_EQ(gt.getValue(openvdb::Coord(48, 48, k)), 2);
    const openvdb::Vec3f nearRed = scene.color->getConstAccessor().getValue(openvdb::Coord(2, 1, k));
    EXPECT_GT(nearRed[0], 0.85f);
    EXPECT_LT(nearRed[2], 0.1f);
}

TEST(ScanImport, GroundTruthIsTheMajorityOfEachVoxelsPoints)
{
    ScanData scan;
    const auto add = [&](double x, int label, int instance) {
        scan.points.emplace_back(float(x), 0.1f, 0.1f);
        scan.normals.emplace_back(0.0f, 0.0f, 1.0f);
        scan.labels.push_back(label);
        scan.instances.push_back(instance);
    };
    // voxel 5: 3, 3, 5 -> 3 (instances 2, 9, 9 -> 9)
    add(0.100, 3, 2);
    add(0.097, 3, 9);
    add(0.1099, 5, 9);   // still nearest to voxel 5's centre (0.10)
    add(0.1101, 8, 4);   // nearest to voxel 6 (0.12): its only vote
    // voxel 8: a tie 7 : 4 goes to the smaller id
    add(0.160, 7, 0);
    add(0.161, 4, 0);
    // voxel 11: unlabeled points do not vote
    add(0.220, 0, 0);
    add(0.221, 0, 0);
    add(0.222, 6, 1);
    // voxel 14: only unlabeled (and -1 = ignore) points: nothing written
    add(0.280, 0, 0);
    add(0.281, -1, 0);
    const Scene scene = importScan(scan, params());
    ASSERT_TRUE(scene.gtLabel && scene.gtInstance);
    EXPECT_EQ(scene.gtLabel->getName(), "gt_label");
    EXPECT_EQ(scene.gtInstance->getName(), "gt_instance");
    auto label = scene.gtLabel->getConstAccessor();
    auto instance = scene.gtInstance->getConstAccessor();
    const auto at = [](int i) { return openvdb::Coord(i, 5, 5); };
    EXPECT_EQ(label.getValue(at(5)), 3);
    EXPECT_EQ(instance.getValue(at(5)), 9);
    EXPECT_EQ(label.getValue(at(6)), 8);
    EXPECT_EQ(instance.getValue(at(6)), 4);
    EXPECT_EQ(label.getValue(at(8)), 4);
    EXPECT_FALSE(instance.isValueOn(at(8)));
    EXPECT_EQ(label.getValue(at(11)), 6);
    EXPECT_FALSE(label.isValueOn(at(14)));
    EXPECT_EQ(scene.gtLabel->activeVoxelCount(), 4u);
    EXPECT_EQ(scene.gtInstance->activeVoxelCount(), 3u);
    for (int i : {5, 6, 8, 11}) EXPECT_TRUE(scene.sdf->getConstAccessor().isValueOn(at(i))) << "labelled voxels are observed";
}

TEST(ScanImport, SameGridsForAnyNumberOfThreads)
{
    const ScanData scan = sphereCloud(Eigen::Vector3d(0, 0, 0), 0.3, 12000);
    const auto importWith = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        return importScan(scan, params(0.01));
    };
    const Scene one = importWith(1), two = importWith(2);
    ASSERT_EQ(one.activeVoxelCount(), two.activeVoxelCount());
    auto sdf = two.sdf->getConstAccessor();
    auto weight = two.weight->getConstAccessor();
    auto color = two.color->getConstAccessor();
    auto weightOne = one.weight->getConstAccessor();
    auto colorOne = one.color->getConstAccessor();
    for (auto it = one.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Coord ijk = it.getCoord();
        ASSERT_TRUE(sdf.isValueOn(ijk));
        ASSERT_EQ(sdf.getValue(ijk), *it) << ijk;
        ASSERT_EQ(weight.getValue(ijk), weightOne.getValue(ijk)) << ijk;
        ASSERT_EQ(color.getValue(ijk), colorOne.getValue(ijk)) << ijk;
    }
}

TEST(ScanImport, ImportingIntoASceneIsImportingBothScansAtOnce)
{
    ScanData all = sphereCloud(Eigen::Vector3d(0.05, 0, 0), 0.3, 12000), even, odd;
    for (size_t i = 0; i < all.points.size(); ++i) {
        all.normals.push_back((all.points[i] - Eigen::Vector3f(0.05f, 0, 0)).normalized());
        all.labels.push_back(i % 2 ? 2 : 1);
        ScanData& half = i % 2 ? odd : even;
        half.points.push_back(all.points[i]);
        half.normals.push_back(all.normals[i]);
        half.colors.push_back(all.colors[i]);
        half.labels.push_back(all.labels[i]);
    }
    const Scene once = importScan(all, params(0.01));
    Scene merged = importScan(even, params(0.01));
    merged.label = merged.createLabelGrid("label");
    merged.label->tree().setValueOn(openvdb::Coord(30, 0, 0), 7);
    const openvdb::Int32Grid::Ptr evenTruth = merged.gtLabel->deepCopy();
    importScanInto(odd, params(0.05), merged); // the scene's 1 cm voxels, not 5 cm

    ASSERT_EQ(merged.activeVoxelCount(), once.activeVoxelCount());
    const double trunc = merged.truncation();
    auto sdf = merged.sdf->getConstAccessor();
    auto weight = merged.weight->getConstAccessor(), weightOnce = once.weight->getConstAccessor();
    auto color = merged.color->getConstAccessor(), colorOnce = once.color->getConstAccessor();
    size_t compared = 0;
    for (auto it = once.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Coord ijk = it.getCoord();
        ASSERT_TRUE(sdf.isValueOn(ijk)) << ijk;
        EXPECT_NEAR(weight.getValue(ijk), weightOnce.getValue(ijk), 1e-4 * weightOnce.getValue(ijk)) << ijk;
        if (std::abs(*it) > 0.9 * trunc || std::abs(sdf.getValue(ijk)) > 0.9 * trunc) continue; // the clamp
        ++compared;
        ASSERT_NEAR(sdf.getValue(ijk), *it, 1e-6) << ijk;
        ASSERT_LT((color.getValue(ijk) - colorOnce.getValue(ijk)).length(), 1e-4f) << ijk;
    }
    EXPECT_GT(compared, once.activeVoxelCount() / 2);
    EXPECT_EQ(merged.label->activeVoxelCount(), 1u) << "labels are kept";
    EXPECT_EQ(merged.label->tree().getValue(openvdb::Coord(30, 0, 0)), 7);
    ASSERT_TRUE(merged.gtLabel);
    EXPECT_GE(merged.gtLabel->activeVoxelCount(), evenTruth->activeVoxelCount());
    auto truth = merged.gtLabel->getConstAccessor();
    for (auto it = evenTruth->cbeginValueOn(); it; ++it) ASSERT_EQ(truth.getValue(it.getCoord()), *it) << "the scene's truth wins";
}

TEST(ScanImport, BadScansAndParametersAreInputErrors)
{
    ScanData scan = planeCloud(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ(), 0.2, 0.01);
    EXPECT_THROW(importScan(ScanData{}, params()), InputError);
    ImportParams p = params();
    p.truncation = 0.5 * p.voxelSize;
    EXPECT_THROW(importScan(scan, p), InputError);
    p.truncation = 13 * p.voxelSize;
    EXPECT_THROW(importScan(scan, p), InputError);
    p = params();
    p.voxelSize = -1;
    EXPECT_THROW(importScan(scan, p), InputError);
    p = params();
    p.normalNeighbours = 2;
    EXPECT_THROW(importScan(scan, p), InputError);
    ScanData bad = scan;
    bad.labels.assign(3, 1);
    EXPECT_THROW(importScan(bad, params()), InputError);
    bad = scan;
    bad.triangles.push_back({0, 1, int(scan.points.size())});
    EXPECT_THROW(importScan(bad, params()), InputError);
    bad = scan;
    bad.points[3].y() = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(importScan(bad, params()), InputError);
    bad = scan;
    bad.points[0].x() = 1e9f;
    EXPECT_THROW(importScan(bad, params()), InputError) << "beyond the grid's coordinates at 2 cm";
}

// ------------------------------------------------------------------------- ScanNet scene0000_00

TEST(ScanImport, ScanNetScene0000AtTwoCentimetres)
{
    VDBPAINT_REQUIRE_DATA("scannet-scene0000/scene0000_00.labels.ply");
    const ScanData scan = readPly(scanNetPly());
    ASSERT_EQ(scan.points.size(), 81369u);
    ASSERT_EQ(scan.labels.size(), scan.points.size());
    ASSERT_EQ(scan.instances.size(), scan.points.size());
    ASSERT_EQ(scan.colors.size(), scan.points.size());
    EXPECT_TRUE(scan.normals.empty());
    EXPECT_TRUE(scan.triangles.empty());

    const auto start = std::chrono::steady_clock::now();
    const Scene scene = importScan(scan, params());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(scene.gtLabel);

    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*scene.sdf);
    auto gt = scene.gtLabel->getConstAccessor();
    size_t labelled = 0, missing = 0, inBandPoints = 0;
    std::vector<double> absSdf;
    for (size_t i = 0; i < scan.points.size(); ++i) {
        const Eigen::Vector3d x = scan.points[i].cast<double>();
        if (scan.labels[i] > 0) {
            ++labelled;
            const openvdb::Coord ijk = scene.transform()->worldToIndexCellCentered(openvdb::Vec3d(x.x(), x.y(), x.z()));
            missing += !(gt.isValueOn(ijk) && gt.getValue(ijk) > 0);
        }
        if (inBand(scene, x)) {
            ++inBandPoints;
            absSdf.push_back(std::abs(sampler.wsSample(openvdb::Vec3d(x.x(), x.y(), x.z()))));
        }
    }
    EXPECT_GT(labelled, 70000u);
    EXPECT_EQ(missing, 0u) << "every labelled point's voxel has a gt_label";
    EXPECT_GT(double(inBandPoints) / double(scan.points.size()), 0.99);
    ASSERT_FALSE(absSdf.empty());
    std::nth_element(absSdf.begin(), absSdf.begin() + long(absSdf.size() / 2), absSdf.end());
    const double median = absSdf[absSdf.size() / 2];
    EXPECT_LT(median, 0.5 * kVoxel);
    std::printf("scene0000_00 at 2 cm: %.3f s, %llu active voxels, %llu gt-labelled voxels, median |sdf| at the points "
                "%.2f mm (%.3f voxels), %.2f%% in band\n",
                seconds, (unsigned long long)scene.activeVoxelCount(), (unsigned long long)scene.gtLabel->activeVoxelCount(),
                median * 1000, median / kVoxel, 100.0 * double(inBandPoints) / double(scan.points.size()));
}

TEST(CliImport, ScanNetSceneImportsAndInfoShowsTheGroundTruth)
{
    VDBPAINT_REQUIRE_DATA("scannet-scene0000/scene0000_00.labels.ply");
    TempDir tmp;
    const fs::path classes = sharedData() / "scannet-scene0000" / "nyu40-classes.txt";
    const CliResult r = runCli(tmp.path, "import '" + scanNetPly().string() + "' -o scene.vdb --classes '" + classes.string() + "'");
    ASSERT_EQ(r.rc, 0) << r.err;
    const std::string last = r.lastLine();
    for (const char* part : {"imported 81369 points", "active voxels", "MiB", "gt-labelled voxels", "scene.vdb"})
        EXPECT_NE(last.find(part), std::string::npos) << part << " not in: " << last;
    EXPECT_NE(r.err.find("reading"), std::string::npos) << "progress goes to stderr: " << r.err;
    for (const auto& e : fs::directory_iterator(tmp.path))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();

    const CliResult info = runCli(tmp.path, "info scene.vdb");
    ASSERT_EQ(info.rc, 0) << info.err;
    for (const char* part : {"grid 'sdf'", "level set", "grid 'weight'", "grid 'color'", "grid 'gt_label'", "grid 'gt_instance'",
                             "voxel 0.02 m", "wall", "refrigerator"})
        EXPECT_NE(info.out.find(part), std::string::npos) << part << " not in:\n" << info.out;

    const Scene scene = Scene::load(tmp.path / "scene.vdb");
    EXPECT_DOUBLE_EQ(scene.truncation(), 0.08) << "default: 4 voxels";
    ASSERT_TRUE(scene.gtLabel);
    EXPECT_GT(scene.gtLabel->activeVoxelCount(), 10000u);
    ASSERT_NE(scene.classes.find("wall"), nullptr);
    EXPECT_EQ(scene.classes.find("wall")->id, 1);
}

TEST(CliImport, HelpListsOptionsAndDefaults)
{
    TempDir tmp;
    const CliResult r = runCli(tmp.path, "import --help");
    ASSERT_EQ(r.rc, 0) << r.err;
    for (const char* part : {"SCAN", "--output", "--voxel", "0.02", "--trunc", "4 voxels", "--classes", "--viewpoint", "metres"})
        EXPECT_NE(r.out.find(part), std::string::npos) << part << " not in:\n" << r.out;
}

TEST(CliImport, BadFileFailsNamingItAndWritesNothing)
{
    TempDir tmp;
    std::ofstream(tmp.path / "bad.ply") << "this is not a scan at all\n";
    CliResult r = runCli(tmp.path, "import bad.ply -o scene.vdb");
    EXPECT_EQ(r.rc, 1) << r.err;
    EXPECT_NE(r.err.find("bad.ply"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "scene.vdb"));

    std::ofstream(tmp.path / "cut.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                           "property float z\nend_header\n0 0 0\n1 1\n";
    r = runCli(tmp.path, "import cut.ply -o scene.vdb");
    EXPECT_EQ(r.rc, 1) << r.err;
    EXPECT_NE(r.err.find("cut.ply"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("expected 3 vertices, file ends after 1"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path / "scene.vdb"));

    r = runCli(tmp.path, "import missing.ply -o scene.vdb");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("missing.ply"), std::string::npos) << r.err;
}
