// Tests for label/GeodesicLabels.h and the solver's geodesic prior: averaged normals smooth a
// scan's noise but keep its creases; labels meet at colour edges rather than half way between
// the strokes, follow the user labels as they change, do not depend on the thread count, and bad
// parameters are refused.
#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/GeodesicLabels.h"
#include "vdbpaint/label/Labeling.h"
#include "vdbpaint/segment/internal/SurfaceGraph.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Fraction of the half-plane's surface voxels (z = 0) with class @a id in @a labels.
double labelledFraction(const openvdb::Int32Grid& labels, bool left, int id)
{
    int hits = 0, total = 0;
    for (int x = left ? -kPlaneHalfWidth : 0; x < (left ? 0 : kPlaneHalfWidth); ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y, ++total) hits += labels.tree().getValue(openvdb::Coord(x, y, 0)) == id;
    return double(hits) / total;
}

/// The two-colour plane with a red dab far left (x = -25 voxels) and a blue one just right of the
/// colour edge (x = 3): the point half way between them is well inside the red half.
Scene planeWithTwoDabs()
{
    Scene scene = twoColourPlane();
    paintUserLabels(scene, 1, 0.02, {Eigen::Vector3d(-0.25, 0.0, 0.0)});
    paintUserLabels(scene, 2, 0.02, {Eigen::Vector3d(0.03, 0.0, 0.0)});
    return scene;
}

/// Mean angle (radians) between the normals of neighbouring surface voxels of the floor
/// (z = 0, x in [8, 32)), and the mean normal of the floor and of the wall (x = 0, z in [8, 32)).
struct NormalSpread {
    double neighbourAngle = 0;
    openvdb::Vec3f floor{0.0f}, wall{0.0f};
};

NormalSpread normalSpread(const Scene& scene, int radius)
{
    internal::IndexTree index(scene.sdf->tree(), 0, openvdb::TopologyCopy());
    const std::vector<internal::SurfaceVoxel> voxels = internal::numberSurfaceVoxels(scene, index, radius);
    const auto normalAt = [&](int x, int y, int z) { return voxels[size_t(index.getValue(openvdb::Coord(x, y, z)))].normal; };
    NormalSpread spread;
    int steps = 0;
    for (int i = 8; i < 32; ++i)
        for (int y = 8; y < 22; ++y) {
            spread.neighbourAngle += std::acos(std::clamp(normalAt(i, y, 0).dot(normalAt(i + 1, y, 0)), -1.0f, 1.0f));
            ++steps;
            spread.floor += normalAt(i, y, 0);
            spread.wall += normalAt(0, y, i);
        }
    spread.neighbourAngle /= steps;
    spread.floor.normalize();
    spread.wall.normalize();
    return spread;
}

TEST(GeodesicLabels, AveragedNormalsSmoothTheScanNoiseAndKeepTheCrease)
{
    const Scene scene = floorAndWall(0.3f); // sdf moved by up to 0.3 voxel
    const NormalSpread own = normalSpread(scene, 0), averaged = normalSpread(scene, GeodesicParams{}.normalRadius);
    EXPECT_GT(own.neighbourAngle, 0.1);
    EXPECT_LT(averaged.neighbourAngle, own.neighbourAngle / 4);
    EXPECT_GT(averaged.floor.dot(openvdb::Vec3f(0, 0, 1)), 0.999f); // the floor faces up, the wall along +x
    EXPECT_GT(averaged.wall.dot(openvdb::Vec3f(1, 0, 0)), 0.999f);
}

TEST(GeodesicLabels, LabelsMeetAtTheColourEdgeNotHalfWayBetweenTheStrokes)
{
    const Scene scene = planeWithTwoDabs();
    GeodesicStats stats;
    const openvdb::Int32Grid::Ptr labels = geodesicLabels(scene, GeodesicParams{}, &stats);
    EXPECT_EQ(stats.surfaceVoxels, size_t(3 * 4 * kPlaneHalfWidth * kPlaneHalfWidth));
    EXPECT_EQ(stats.reached, stats.surfaceVoxels);
    EXPECT_GT(stats.seeds, 0u);
    EXPECT_GT(labelledFraction(*labels, true, 1), 0.99);
    EXPECT_GT(labelledFraction(*labels, false, 2), 0.99);
    EXPECT_EQ(labels->tree().getValue(openvdb::Coord(0, 0, 3)), 0); // not a surface voxel
    EXPECT_FALSE(labels->tree().isValueOn(openvdb::Coord(0, 0, 3)));
}

TEST(GeodesicLabels, WithoutTheColourCostTheyMeetNearerHalfWay)
{
    const Scene scene = planeWithTwoDabs();
    GeodesicParams params;
    params.colourWeight = 0.0;
    const openvdb::Int32Grid::Ptr labels = geodesicLabels(scene, params);
    EXPECT_LT(labelledFraction(*labels, true, 1), 0.8);
    EXPECT_GT(labelledFraction(*labels, false, 2), 0.99);
}

TEST(GeodesicLabels, NoUserLabelsLabelNothing)
{
    const Scene scene = twoColourPlane();
    GeodesicStats stats;
    EXPECT_EQ(geodesicLabels(scene, GeodesicParams{}, &stats)->activeVoxelCount(), 0u);
    EXPECT_EQ(stats.reached, 0u);
}

TEST(GeodesicLabels, DoNotDependOnTheThreadCount)
{
    const Scene scene = colouredPlane([](int x, int y) { return openvdb::Vec3f(float((x / 7) & 1), float((y / 5) & 1), 0.3f); });
    Scene painted = scene;
    for (int k = 0; k < 6; ++k) paintUserLabels(painted, 1 + k % 3, 0.02, {Eigen::Vector3d(-0.25 + 0.09 * k, 0.04 * (k % 3) - 0.04, 0.0)});
    openvdb::Int32Grid::Ptr one, many;
    {
        tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
        one = geodesicLabels(painted, GeodesicParams{});
    }
    many = geodesicLabels(painted, GeodesicParams{});
    ASSERT_EQ(one->activeVoxelCount(), many->activeVoxelCount());
    for (auto it = one->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, many->tree().getValue(it.getCoord())) << it.getCoord();
}

TEST(GeodesicLabels, RefusesBadParameters)
{
    const Scene scene = twoColourPlane();
    for (const auto& set : std::vector<std::function<void(GeodesicParams&)>>{
             [](GeodesicParams& p) { p.lengthCost = 0.0; }, [](GeodesicParams& p) { p.tolerance = -1.0; },
             [](GeodesicParams& p) { p.colourWeight = std::nan(""); }, [](GeodesicParams& p) { p.convexFactor = 1.5; },
             [](GeodesicParams& p) { p.normalRadius = -1; }, [](GeodesicParams& p) { p.normalRadius = 5; }}) {
        GeodesicParams params;
        set(params);
        EXPECT_THROW(geodesicLabels(scene, params), InputError);
    }
    MeanFieldParams solverParams;
    solverParams.thetaGeodesic = -1.0;
    Scene copy = scene;
    EXPECT_THROW({ MeanFieldSolver solver(copy, solverParams); }, InputError);
}

TEST(GeodesicPrior, MovesTheSolversBoundaryToTheColourEdgeAndFollowsAnUndo)
{
    // Colour kernels off: only the prior knows where the edge is.
    Scene scene = twoColourPlane();
    MeanFieldParams params;
    params.thetaA = 0.0;
    params.thetaN = 0.0;
    params.thetaGeodesic = 2.0;
    MeanFieldSolver solver(scene, params);
    applyStroke(scene, solver, paintAt(1, -0.25, 0.0, 0.02));
    const UserLabelEdit blue = applyStroke(scene, solver, paintAt(2, 0.03, 0.0, 0.02));
    ASSERT_TRUE(solveToConvergence(solver, 400).converged);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, true, 1), 0.97);
    EXPECT_GT(halfFraction(scene, false, 2), 0.97);
    // Without the blue stroke, the prior gives the whole plane to red.
    undoStroke(scene, solver, blue);
    ASSERT_TRUE(solveToConvergence(solver, 400).converged);
    solver.writeLabels();
    EXPECT_GT(halfFraction(scene, false, 1), 0.97);
}

} // namespace
