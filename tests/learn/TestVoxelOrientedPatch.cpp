// Voxel-oriented patches, their geometric features and the baseline features on analytic scenes
// built voxel by voxel.
#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/BaselineFeatures.h"
#include "vdbpaint/learn/VoxelOrientedPatch.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>

using namespace vdbpaint;

namespace {

constexpr double kVoxel = 0.01, kTrunc = 0.04;
constexpr int kHalfWidth = 30; ///< in-plane voxels each side of 0

using ColourAt = std::function<openvdb::Vec3f(int u, int v)>;

/// A plane perpendicular to grid axis @a axis through index 0, facing @a facing (+1/-1), 7 voxels
/// thick with the exact signed distance, in-plane coordinates (u, v) = the next two axes
/// (cyclically) in [-kHalfWidth, kHalfWidth), coloured @a colourAt(u, v).
Scene plane(int axis, int facing, const ColourAt& colourAt, int halfWidth = kHalfWidth)
{
    Scene scene(kVoxel, kTrunc);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    for (int u = -halfWidth; u < halfWidth; ++u)
        for (int v = -halfWidth; v < halfWidth; ++v)
            for (int w = -3; w <= 3; ++w) {
                openvdb::Coord ijk;
                ijk[axis] = w;
                ijk[(axis + 1) % 3] = u;
                ijk[(axis + 2) % 3] = v;
                sdf.setValue(ijk, static_cast<float>(facing * w * kVoxel));
                weight.setValue(ijk, 1.0f);
                color.setValue(ijk, colourAt(u, v));
            }
    return scene;
}

/// The paper's patch (13 x 13 pixels of 1 cm) without the geometric context: the layout these
/// tests check pixel by pixel.
const VopParams kPaper = paperVopParams();

SceneFrame zUp()
{
    SceneFrame f;
    f.up = Eigen::Vector3f(0, 0, 1);
    f.floorHeight = 0.0f;
    return f;
}

std::vector<float> featuresAt(const VoxelFeatures& f, const openvdb::Coord& ijk)
{
    std::vector<float> out(f.dimension());
    f.compute({ijk}, out.data());
    return out;
}

/// Pearson correlation of the finite pairs of the first @a n values.
double correlation(const std::vector<float>& a, const std::vector<float>& b, int n)
{
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    int m = 0;
    for (int i = 0; i < n; ++i) {
        if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
        sa += a[i];
        sb += b[i];
        saa += double(a[i]) * a[i];
        sbb += double(b[i]) * b[i];
        sab += double(a[i]) * b[i];
        ++m;
    }
    const double cov = sab - sa * sb / m, va = saa - sa * sa / m, vb = sbb - sb * sb / m;
    return cov / std::sqrt(va * vb);
}

/// One channel (0 L, 1 a', 2 b') of the patch part.
std::vector<float> channel(const std::vector<float>& f, int pixels, int c)
{
    std::vector<float> out(pixels);
    for (int p = 0; p < pixels; ++p) out[p] = f[3 * p + c];
    return out;
}

const openvdb::Vec3f kRed(0.8f, 0.1f, 0.1f), kBlue(0.1f, 0.2f, 0.8f), kGreen(0.2f, 0.7f, 0.2f), kGrey(0.5f, 0.5f, 0.5f);

/// An asymmetric pattern: red for u < 0, blue for u >= 0, a green block, a grey stripe.
openvdb::Vec3f pattern(int u, int v)
{
    if (u >= 2 && u <= 4 && v >= -5 && v <= -1) return kGreen;
    if (v == 3 && u < 0) return kGrey;
    return u < 0 ? kRed : kBlue;
}

std::vector<openvdb::Coord> bandVoxels(const Scene& scene)
{
    std::vector<openvdb::Coord> voxels;
    for (auto it = scene.sdf->tree().cbeginValueOn(); it; ++it)
        if (std::abs(*it) < scene.truncation()) voxels.push_back(it.getCoord());
    return voxels;
}

bool sameBits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

} // namespace

TEST(VopLab, KnownColoursConvert)
{
    const Eigen::Vector3f white = rgbToLab({1, 1, 1});
    EXPECT_NEAR(white[0], 100.0f, 0.05f);
    EXPECT_NEAR(white[1], 0.0f, 0.05f);
    EXPECT_NEAR(white[2], 0.0f, 0.05f);
    const Eigen::Vector3f black = rgbToLab({0, 0, 0});
    EXPECT_NEAR(black[0], 0.0f, 0.05f);
    EXPECT_NEAR(black[1], 0.0f, 0.05f);
    const Eigen::Vector3f red = rgbToLab({1, 0, 0}); // sRGB red, D65: (53.24, 80.09, 67.20)
    EXPECT_NEAR(red[0], 53.24f, 0.3f);
    EXPECT_NEAR(red[1], 80.09f, 0.5f);
    EXPECT_NEAR(red[2], 67.20f, 0.5f);
    const Eigen::Vector3f grey = rgbToLab({0.5f, 0.5f, 0.5f}); // sRGB gamma: L 53.39, not 76
    EXPECT_NEAR(grey[0], 53.39f, 0.3f);
    EXPECT_NEAR(grey[1], 0.0f, 0.05f);
    const Eigen::Vector3f blue = rgbToLab({0, 0, 1}); // (32.30, 79.19, -107.86)
    EXPECT_NEAR(blue[0], 32.30f, 0.3f);
    EXPECT_NEAR(blue[2], -107.86f, 0.6f);
}

TEST(VopLab, RatioGuard)
{
    const Eigen::Vector3f c = vopChannels({50.0f, 30.0f, 10.0f});
    EXPECT_FLOAT_EQ(c[0], 50.0f);
    EXPECT_FLOAT_EQ(c[1], 0.75f);
    EXPECT_FLOAT_EQ(c[2], 0.25f);
    // a + b ~ 0: the denominator becomes +-epsilon (1 Lab unit), the ratios are clamped to 10.
    const Eigen::Vector3f grey = vopChannels({50.0f, 0.3f, -0.29f});
    EXPECT_FLOAT_EQ(grey[1], 0.3f);
    EXPECT_FLOAT_EQ(grey[2], -0.29f);
    const Eigen::Vector3f zero = vopChannels({50.0f, 0.0f, 0.0f});
    EXPECT_FLOAT_EQ(zero[1], 0.0f);
    const Eigen::Vector3f big = vopChannels({50.0f, 40.0f, -38.0f}); // 40 / 2 = 20 -> clamped
    EXPECT_FLOAT_EQ(big[1], 10.0f);
    EXPECT_FLOAT_EQ(big[2], -10.0f);
    const Eigen::Vector3f neg = vopChannels({50.0f, 0.2f, -0.9f}); // s = -0.7 -> d = -1
    EXPECT_FLOAT_EQ(neg[1], -0.2f);
    EXPECT_FLOAT_EQ(neg[2], 0.9f);
}

TEST(VoxelOrientedPatch, LayoutAndParameterChecks)
{
    const Scene scene = plane(2, 1, [](int, int) { return kGrey; });
    const VoxelOrientedPatch vop(scene, zUp());
    EXPECT_EQ(vop.pairable(), 7 * 7 * 3);
    EXPECT_EQ(vop.dimension(), 7 * 7 * 3 + 2 + GeometricContext::kShapeValues + GeometricContext::kRoomValues);
    EXPECT_EQ(vop.grouped(), GeometricContext::kShapeValues + GeometricContext::kRoomValues);
    EXPECT_EQ(VoxelOrientedPatch(scene, zUp(), kPaper).grouped(), 0);
    const VoxelOrientedPatch paper(scene, zUp(), kPaper);
    EXPECT_EQ(paper.pairable(), 13 * 13 * 3);
    EXPECT_EQ(paper.dimension(), 13 * 13 * 3 + 2);
    VopParams even;
    even.patchSize = 12;
    EXPECT_THROW(VoxelOrientedPatch(scene, zUp(), even), InputError);
    VopParams badPixel;
    badPixel.pixelSize = 0.0;
    EXPECT_THROW(VoxelOrientedPatch(scene, zUp(), badPixel), InputError);
    SceneFrame notUnit = zUp();
    notUnit.up = Eigen::Vector3f(0, 0, 2);
    EXPECT_THROW(VoxelOrientedPatch(scene, notUnit), InputError);
}

TEST(VoxelOrientedPatch, LayoutTextRoundTrips)
{
    VopParams params;
    params.patchSize = 7;
    params.pixelSize = 0.02;
    params.geometricContext = false;
    const VopParams back = vopParamsFromLayout(vopLayout(params));
    EXPECT_EQ(back.patchSize, 7);
    EXPECT_DOUBLE_EQ(back.pixelSize, 0.02);
    EXPECT_FALSE(back.geometricContext);
    VopParams wide;
    wide.contextBlocks = {1, 3, 5};
    EXPECT_EQ(vopLayout(wide), "vop patch=7 pixel=0.02 context=1,3,5");
    EXPECT_EQ(vopParamsFromLayout(vopLayout(wide)).contextBlocks, (std::vector<int>{1, 3, 5}));
    EXPECT_TRUE(vopParamsFromLayout("vop patch=7 pixel=0.02 context=1").geometricContext);
    const VopParams legacy = vopParamsFromLayout("");
    EXPECT_EQ(legacy.patchSize, 13);
    EXPECT_FALSE(legacy.geometricContext);
    EXPECT_THROW(vopParamsFromLayout("box patch=7 pixel=0.02 context=1"), InputError);
    EXPECT_THROW(vopParamsFromLayout("vop patch=x pixel=0.02 context=1"), InputError);
    EXPECT_THROW(vopParamsFromLayout("vop patch=7 pixel=0.02 context=1 more"), InputError);
}

TEST(VoxelOrientedPatch, UniformPlaneIsUniformAndValid)
{
    const openvdb::Vec3f rgb(0.3f, 0.6f, 0.2f);
    const Scene scene = plane(2, 1, [&](int, int) { return rgb; });
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    const Eigen::Vector3f expected = vopChannels(rgbToLab({rgb.x(), rgb.y(), rgb.z()}));
    for (const openvdb::Coord ijk : {openvdb::Coord(0, 0, 0), openvdb::Coord(-5, 7, 0), openvdb::Coord(3, 2, 2), openvdb::Coord(1, -4, -2)}) {
        const std::vector<float> f = featuresAt(vop, ijk);
        for (int p = 0; p < 169; ++p)
            for (int c = 0; c < 3; ++c) ASSERT_NEAR(f[3 * p + c], expected[c], 1e-4f) << "pixel " << p << " channel " << c << " at " << ijk;
        EXPECT_NEAR(f[vop.pairable()], 0.0f, 1e-3f);                       // floor: normal along up
        EXPECT_NEAR(f[vop.pairable() + 1], ijk.z() * kVoxel, 1e-6f);       // height above z = 0
    }
}

TEST(VoxelOrientedPatch, PixelsBeyondThePlaneEdgeAreNaN)
{
    const Scene scene = plane(2, 1, [](int, int) { return kGreen; });
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    // Uniform colour: no gradient, no rotation; the initial x-axis of normal +z is +x. Voxel
    // x = 27: pixel column c lies at x = 27 + c - 6, beyond the plane (x >= 30) from c = 9 on.
    const std::vector<float> f = featuresAt(vop, openvdb::Coord(27, 0, 0));
    for (int row = 0; row < 13; ++row)
        for (int col = 0; col < 13; ++col)
            for (int c = 0; c < 3; ++c) {
                const float value = f[3 * (row * 13 + col) + c];
                if (col >= 9) EXPECT_TRUE(std::isnan(value)) << row << "," << col;
                else EXPECT_TRUE(std::isfinite(value)) << row << "," << col;
            }
    EXPECT_TRUE(std::isfinite(f[vop.pairable()]));
    EXPECT_TRUE(std::isfinite(f[vop.pairable() + 1]));
}

TEST(VoxelOrientedPatch, UnobservedWeightZeroIsNaN)
{
    Scene scene = plane(2, 1, [](int, int) { return kGreen; });
    auto weight = scene.weight->getAccessor();
    for (int y = -30; y < 30; ++y)
        for (int z = -3; z <= 3; ++z) weight.setValue(openvdb::Coord(-2, y, z), 0.0f); // a seam of empty space
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    const std::vector<float> f = featuresAt(vop, openvdb::Coord(0, 0, 0));
    for (int row = 0; row < 13; ++row)
        for (int col = 0; col < 13; ++col) EXPECT_EQ(std::isnan(f[3 * (row * 13 + col)]), col == 4) << row << "," << col;
}

TEST(VoxelOrientedPatch, PatchRotatesWithTheSceneInPlane)
{
    // Scene B is scene A turned by 90 degrees about z: colourB(x, y) = colourA(y, -x), so voxel
    // (x, y) of A is voxel (-y, x) of B.
    const Scene a = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const Scene b = plane(2, 1, [](int x, int y) { return pattern(y, -x); });
    const VoxelOrientedPatch vopA(a, zUp(), kPaper), vopB(b, zUp(), kPaper);
    int compared = 0;
    for (const openvdb::Coord ijk : {openvdb::Coord(1, -2, 0), openvdb::Coord(-2, 4, 0), openvdb::Coord(2, 1, 1), openvdb::Coord(0, 0, -1)}) {
        const std::vector<float> fa = featuresAt(vopA, ijk);
        const std::vector<float> fb = featuresAt(vopB, openvdb::Coord(-ijk.y(), ijk.x(), ijk.z()));
        const double rL = correlation(channel(fa, 169, 0), channel(fb, 169, 0), 169);
        const double rAll = correlation(fa, fb, vopA.pairable());
        EXPECT_GT(rL, 0.95) << ijk;
        EXPECT_GT(rAll, 0.95) << ijk;
        // Without the rotation the two would differ: the unrotated patches correlate less.
        ++compared;
    }
    EXPECT_EQ(compared, 4);
    // Control: the same voxel coordinates in both scenes do not match (the test can fail).
    const std::vector<float> fa = featuresAt(vopA, openvdb::Coord(1, -2, 0));
    const std::vector<float> fb = featuresAt(vopB, openvdb::Coord(1, -2, 0));
    EXPECT_LT(correlation(channel(fa, 169, 0), channel(fb, 169, 0), 169), 0.9);
}

TEST(VoxelOrientedPatch, PatchRotatesWithTheSceneByThirtyDegrees)
{
    // A continuous pattern turned by 30 degrees: nearest-voxel sampling differs, the content not.
    const double t = openvdb::math::pi<double>() / 6, c = std::cos(t), s = std::sin(t);
    const auto continuous = [](double x, double y) {
        if ((x - 3) * (x - 3) + (y + 3) * (y + 3) < 6.0) return kGreen;
        return x < -0.5 ? kRed : kBlue;
    };
    const Scene a = plane(2, 1, [&](int x, int y) { return continuous(x, y); });
    const Scene b = plane(2, 1, [&](int x, int y) { return continuous(c * x + s * y, -s * x + c * y); }); // A turned by +30
    const VoxelOrientedPatch vopA(a, zUp(), kPaper), vopB(b, zUp(), kPaper);
    const std::vector<float> fa = featuresAt(vopA, openvdb::Coord(0, 0, 0));
    const std::vector<float> fb = featuresAt(vopB, openvdb::Coord(0, 0, 0));
    EXPECT_GT(correlation(channel(fa, 169, 0), channel(fb, 169, 0), 169), 0.85);
}

TEST(VoxelOrientedPatch, FloorAndWallWithTheSamePatternGiveTheSameVop)
{
    // 3D rotation invariance: the pattern on the floor (normal +z) and on a wall (normal +x,
    // in-plane coordinates (y, z), content turned by 90 degrees as well).
    const Scene floor = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const Scene wall = plane(0, 1, [](int y, int z) { return pattern(z, -y); });
    const VoxelOrientedPatch vopF(floor, zUp(), kPaper), vopW(wall, zUp(), kPaper);
    const std::vector<float> ff = featuresAt(vopF, openvdb::Coord(1, -2, 0));
    const std::vector<float> fw = featuresAt(vopW, openvdb::Coord(0, 2, 1)); // (y, z) = R (x, y)
    EXPECT_GT(correlation(ff, fw, vopF.pairable()), 0.95);
    EXPECT_NEAR(ff[vopF.pairable()], 0.0, 1e-3);
    EXPECT_NEAR(fw[vopW.pairable()], openvdb::math::pi<double>() / 2, 1e-3);
}

TEST(VoxelOrientedPatch, NormalUpAngleOfFloorWallAndCeiling)
{
    const auto uniform = [](int, int) { return kGrey; };
    const Scene floor = plane(2, 1, uniform), wall = plane(1, -1, uniform), ceiling = plane(2, -1, uniform);
    const VoxelOrientedPatch vf(floor, zUp(), kPaper), vw(wall, zUp(), kPaper), vc(ceiling, zUp(), kPaper);
    EXPECT_NEAR(featuresAt(vf, {0, 0, 0})[vf.pairable()], 0.0, 1e-3);
    EXPECT_NEAR(featuresAt(vw, {0, 0, 0})[vw.pairable()], openvdb::math::pi<double>() / 2, 1e-3);
    EXPECT_NEAR(featuresAt(vc, {0, 0, 0})[vc.pairable()], openvdb::math::pi<double>(), 1e-3);
    // Off the surface within the band, and at the band's edge (one-sided differences).
    EXPECT_NEAR(featuresAt(vf, {0, 0, 3})[vf.pairable()], 0.0, 1e-3);
    EXPECT_NEAR(featuresAt(vw, {5, -3, 2})[vw.pairable()], openvdb::math::pi<double>() / 2, 1e-3);
}

TEST(VoxelOrientedPatch, HeightAboveTheEstimatedFloor)
{
    // 2 cm voxels: a floor at z = 0.1 m and a table top at 0.6 m.
    Scene scene(0.02, 0.04);
    auto sdf = scene.sdf->getAccessor();
    auto weight = scene.weight->getAccessor();
    auto color = scene.color->getAccessor();
    const auto layer = [&](int level, int x0, int x1, int y0, int y1) {
        for (int x = x0; x < x1; ++x)
            for (int y = y0; y < y1; ++y)
                for (int dz = -1; dz <= 1; ++dz) {
                    sdf.setValue({x, y, level + dz}, float(dz * 0.02));
                    weight.setValue({x, y, level + dz}, 1.0f);
                    color.setValue({x, y, level + dz}, kGrey);
                }
    };
    layer(5, 0, 100, 0, 100);
    layer(30, 20, 40, 20, 40);
    const SceneFrame frame = estimateSceneFrame(scene);
    EXPECT_NEAR(frame.floorHeight, 0.1f, 1e-4f);
    const VoxelOrientedPatch vop(scene, frame, kPaper);
    EXPECT_NEAR(featuresAt(vop, {30, 30, 30})[vop.pairable() + 1], 0.5f, 1e-4f);
    EXPECT_NEAR(featuresAt(vop, {30, 30, 31})[vop.pairable() + 1], 0.52f, 1e-4f);
    EXPECT_NEAR(featuresAt(vop, {70, 10, 5})[vop.pairable() + 1], 0.0f, 1e-4f);
}

TEST(VoxelOrientedPatch, DegenerateNormalGivesNaNPatchAndAngle)
{
    Scene scene(kVoxel, kTrunc);
    scene.sdf->tree().setValueOn(openvdb::Coord(5, 5, 5), 0.0f); // no active neighbour
    scene.weight->tree().setValueOn(openvdb::Coord(5, 5, 5), 1.0f);
    scene.color->tree().setValueOn(openvdb::Coord(5, 5, 5), kRed);
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    const std::vector<float> f = featuresAt(vop, {5, 5, 5});
    for (int i = 0; i < vop.pairable() + 1; ++i) ASSERT_TRUE(std::isnan(f[i])) << i;
    EXPECT_NEAR(f[vop.pairable() + 1], 0.05f, 1e-6f);
}

TEST(VoxelOrientedPatch, DeterministicAnyOrderAndThreads)
{
    const Scene scene = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    std::vector<openvdb::Coord> voxels = bandVoxels(scene);
    ASSERT_GT(voxels.size(), 20000u);
    std::mt19937 rng(7);
    std::shuffle(voxels.begin(), voxels.end(), rng);
    const size_t dim = size_t(vop.dimension());
    std::vector<float> one(voxels.size() * dim), two(voxels.size() * dim), again(voxels.size() * dim);
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        vop.compute(voxels, one.data());
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        vop.compute(voxels, two.data());
        vop.compute(voxels, again.data());
    }
    EXPECT_TRUE(sameBits(one, two));
    EXPECT_TRUE(sameBits(two, again));
    // Sorted input (the run path, no sort inside) gives the same rows.
    std::vector<size_t> perm(voxels.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    std::sort(perm.begin(), perm.end(), [&](size_t i, size_t j) { return voxels[i] < voxels[j]; });
    std::vector<openvdb::Coord> sorted(voxels.size());
    for (size_t i = 0; i < perm.size(); ++i) sorted[i] = voxels[perm[i]];
    std::vector<float> fromSorted(voxels.size() * dim);
    vop.compute(sorted, fromSorted.data());
    for (size_t i = 0; i < perm.size(); i += 97)
        ASSERT_EQ(std::memcmp(&fromSorted[i * dim], &one[perm[i] * dim], dim * sizeof(float)), 0) << i;
}

TEST(VoxelOrientedPatch, ComputeLeafAgreesWithCompute)
{
    const Scene scene = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    const size_t dim = size_t(vop.dimension());
    size_t leaves = 0;
    std::vector<int> offsets; // reused: computeLeaf must not depend on what they held
    std::vector<float> out;
    for (auto leaf = scene.sdf->tree().cbeginLeaf(); leaf; ++leaf, ++leaves) {
        vop.computeLeaf(leaf->origin() + openvdb::Coord(3, 1, 2), offsets, out); // any voxel of the leaf
        std::vector<openvdb::Coord> voxels;
        for (int o : offsets) voxels.push_back(leaf->offsetToGlobalCoord(o));
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            if (std::abs(*it) < kTrunc) { ASSERT_TRUE(std::binary_search(offsets.begin(), offsets.end(), int(it.pos()))); }
        }
        ASSERT_EQ(out.size(), voxels.size() * dim);
        std::vector<float> expected(out.size());
        vop.compute(voxels, expected.data());
        ASSERT_TRUE(sameBits(out, expected)) << leaf->origin();
    }
    EXPECT_GT(leaves, 10u);
    vop.computeLeaf(openvdb::Coord(800, 800, 800), offsets, out);
    EXPECT_TRUE(offsets.empty());
    EXPECT_TRUE(out.empty());
}

TEST(VoxelOrientedPatch, RefreshSeesSceneChanges)
{
    Scene scene = plane(2, 1, [](int, int) { return kRed; });
    VoxelOrientedPatch vop(scene, zUp(), kPaper);
    const float before = featuresAt(vop, {0, 0, 0})[0];
    scene.color->tree().setValue(openvdb::Coord(0, 0, 0), kBlue);
    EXPECT_EQ(featuresAt(vop, {0, 0, 0})[3 * 84], before); // a snapshot until refresh()
    vop.refresh();
    EXPECT_NE(featuresAt(vop, {0, 0, 0})[3 * 84], before);  // centre pixel 84 = (6, 6)
}

// ---------------------------------------------------------------------------------------------
// Baselines

TEST(BaselineFeatures, LayoutsShareTheGeometryTail)
{
    const Scene scene = plane(2, 1, [](int, int) { return kGreen; });
    const BoxColourDifference box(scene, zUp());
    const ColourProbe colour(scene, zUp());
    const DepthProbe depth(scene, zUp());
    const VoxelOrientedPatch vop(scene, zUp(), kPaper);
    EXPECT_EQ(box.pairable(), 256);
    EXPECT_EQ(colour.pairable(), 3 * 169);
    EXPECT_EQ(depth.pairable(), 169);
    const std::vector<float> fv = featuresAt(vop, {2, 3, 1});
    for (const VoxelFeatures* f : {static_cast<const VoxelFeatures*>(&box), static_cast<const VoxelFeatures*>(&colour),
                                   static_cast<const VoxelFeatures*>(&depth)}) {
        EXPECT_EQ(f->dimension(), f->pairable() + 2) << f->name();
        const std::vector<float> ff = featuresAt(*f, {2, 3, 1});
        EXPECT_EQ(ff[f->pairable()], fv[vop.pairable()]) << f->name();
        EXPECT_EQ(ff[f->pairable() + 1], fv[vop.pairable() + 1]) << f->name();
    }
    BoxPairParams bad;
    bad.pairs = 0;
    EXPECT_THROW(BoxColourDifference(scene, zUp(), bad), InputError);
    ProbeParams badProbe;
    badProbe.extent = -1;
    EXPECT_THROW(DepthProbe(scene, zUp(), badProbe), InputError);
}

TEST(BaselineFeatures, BoxDifferencesOfAUniformPlaneAreZero)
{
    const Scene scene = plane(2, 1, [](int, int) { return kGreen; });
    const BoxColourDifference box(scene, zUp());
    const std::vector<float> f = featuresAt(box, {0, 0, 0});
    for (int i = 0; i < box.pairable(); ++i) ASSERT_NEAR(f[i], 0.0f, 1e-5f) << i;
}

TEST(BaselineFeatures, BoxDifferencesSeeATwoColourEdge)
{
    const Scene scene = plane(2, 1, [](int x, int) { return x < 0 ? kRed : kBlue; });
    const BoxColourDifference box(scene, zUp());
    const std::vector<float> f = featuresAt(box, {0, 0, 0});
    // Initial frame of normal +z: pixel column c at x = c - 6. Exact means per box.
    const openvdb::Vec3f red = kRed, blue = kBlue;
    const auto mean = [&](const BoxColourDifference::Box& b, int ch) {
        double s = 0;
        for (int col = b.col0; col < b.col1; ++col) s += (col - 6 < 0 ? red : blue)[ch];
        return s / (b.col1 - b.col0);
    };
    int nonZero = 0;
    for (int i = 0; i < box.pairable(); ++i) {
        const auto& pr = box.layout()[i];
        ASSERT_NEAR(f[i], mean(pr.a, pr.channel) - mean(pr.b, pr.channel), 1e-5) << i;
        nonZero += std::abs(f[i]) > 0.05f;
    }
    EXPECT_GT(nonZero, 20);
}

TEST(BaselineFeatures, ProbesReadColourAndSdfAtTheirOffsets)
{
    const Scene scene = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const ColourProbe colour(scene, zUp());
    const DepthProbe depth(scene, zUp());
    const openvdb::Coord centre(2, -1, 1);
    const std::vector<float> fc = featuresAt(colour, centre), fd = featuresAt(depth, centre);
    int valid = 0, invalid = 0;
    for (size_t i = 0; i < colour.offsetsVoxels().size(); ++i) {
        const openvdb::Coord o = colour.offsetsVoxels()[i];
        for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(o[k]), 7) << i;
        const openvdb::Coord p = centre + o;
        const bool observed = scene.sdf->tree().isValueOn(p);
        if (!observed) {
            EXPECT_TRUE(std::isnan(fc[3 * i]) && std::isnan(fd[i])) << i;
            ++invalid;
            continue;
        }
        ++valid;
        const openvdb::Vec3f rgb = scene.color->tree().getValue(p);
        for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(fc[3 * i + c], rgb[c]) << i;
        EXPECT_FLOAT_EQ(fd[i], scene.sdf->tree().getValue(p)) << i;
    }
    EXPECT_GT(valid, 20);
    EXPECT_GT(invalid, 20); // the cube reaches beyond the 7-voxel-thick plane
}

TEST(BaselineFeatures, DeterministicAndLeafwiseLikeCompute)
{
    const Scene scene = plane(2, 1, [](int x, int y) { return pattern(x, y); });
    const BoxColourDifference box(scene, zUp());
    const ColourProbe colour(scene, zUp());
    const DepthProbe depth(scene, zUp());
    std::vector<openvdb::Coord> voxels = bandVoxels(scene);
    std::mt19937 rng(3);
    std::shuffle(voxels.begin(), voxels.end(), rng);
    voxels.resize(5000);
    for (const VoxelFeatures* f : {static_cast<const VoxelFeatures*>(&box), static_cast<const VoxelFeatures*>(&colour),
                                   static_cast<const VoxelFeatures*>(&depth)}) {
        const size_t dim = size_t(f->dimension());
        std::vector<float> one(voxels.size() * dim), two(voxels.size() * dim);
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            f->compute(voxels, one.data());
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
            f->compute(voxels, two.data());
        }
        EXPECT_TRUE(sameBits(one, two)) << f->name();
        const openvdb::Coord origin(0, 0, 0);
        std::vector<int> offsets;
        std::vector<float> out;
        f->computeLeaf(origin, offsets, out);
        ASSERT_FALSE(offsets.empty());
        std::vector<openvdb::Coord> leafVoxels;
        for (int o : offsets) leafVoxels.push_back(origin + openvdb::FloatTree::LeafNodeType::offsetToLocalCoord(openvdb::Index(o)));
        std::vector<float> expected(leafVoxels.size() * dim);
        f->compute(leafVoxels, expected.data());
        EXPECT_TRUE(sameBits(out, expected)) << f->name();
    }
}
