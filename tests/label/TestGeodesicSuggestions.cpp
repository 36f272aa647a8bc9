// Tests for label/GeodesicSuggestions.h and GeodesicPartition's distances: with nothing known the
// whole surface is one unknown region; behind a colour edge from every label is unknown, the far
// end of a painted half is not; covered spots push the next ones away until nothing is left; the
// incremental Dijkstra gives the distances a full one does; bad parameters are refused.
#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/GeodesicSuggestions.h"
#include "vdbpaint/label/UserLabels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;

namespace {

constexpr size_t kSurfaceVoxels = 60 * 60 * 3; // z = -1, 0, 1: |sdf| <= one voxel

} // namespace

TEST(GeodesicSuggestions, NothingKnownSuggestsTheCentreOfTheWholeSurface)
{
    const Scene scene = twoColourPlane();
    const GeodesicPartition partition(scene, GeodesicParams{});
    const GeodesicSuggestionParams params;
    const std::optional<Suggestion> s = GeodesicSuggester(scene, partition, params).next();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->voxels, kSurfaceVoxels);
    EXPECT_NEAR(s->score, params.cap * kSurfaceVoxels, 1e-6 * kSurfaceVoxels); // no path reaches: each weighs the cap
    EXPECT_EQ(s->ijk, Coord(-1, -1, 0));
    EXPECT_NE(s->why.find("voxels from their edge"), std::string::npos) << s->why;
}

TEST(GeodesicSuggestions, BehindTheColourEdgeIsUnknownTheFarEndOfThePaintedHalfIsNot)
{
    Scene scene = twoColourPlane();
    paintUserLabels(scene, 1, 0.03, {Eigen::Vector3d(-0.15, 0.0, 0.0)});
    const GeodesicPartition partition(scene, GeodesicParams{});
    const std::optional<Suggestion> s = GeodesicSuggester(scene, partition, GeodesicSuggestionParams{}).next();
    ASSERT_TRUE(s);
    EXPECT_GE(s->ijk.x(), 0) << s->ijk;                     // on the blue half
    EXPECT_EQ(s->voxels, kSurfaceVoxels / 2) << s->why;     // all of it, and none of the red half
    const std::vector<float> d = partition.distances(scene);
    float farRed = 0.0f, nearBlue = INFINITY;
    for (auto it = partition.numbers().cbeginValueOn(); it; ++it) {
        if (it.getCoord().x() < 0) farRed = std::max(farRed, d[*it]);
        else nearBlue = std::min(nearBlue, d[*it]);
    }
    EXPECT_LT(farRed, 0.1f);
    EXPECT_GT(nearBlue, 0.3f); // the colour step, less the tolerance
}

TEST(GeodesicSuggestions, CoveredSpotsPushTheNextAwayUntilNothingIsLeft)
{
    const Scene scene = colouredPlane([](int, int) { return openvdb::Vec3f(0.5f, 0.5f, 0.5f); });
    GeodesicSuggestionParams params;
    params.threshold = 0.02; // 20 voxels of plain surface
    params.radius = 0.03;
    params.minVoxels = 0;
    const std::vector<Suggestion> spots = suggestGeodesicSpots(scene, GeodesicParams{}, params, 1000);
    ASSERT_GE(spots.size(), 3u);
    EXPECT_LT(spots.size(), 30u); // a 60-voxel square, each spot knowing a 20-voxel disc
    for (size_t i = 0; i < spots.size(); ++i)
        for (size_t j = 0; j < i; ++j) EXPECT_GT((spots[i].position - spots[j].position).length(), params.radius) << i << " " << j;
    for (size_t i = 1; i < spots.size(); ++i) EXPECT_LE(spots[i].score, spots[i - 1].score + 1e-6) << i;
}

TEST(GeodesicSuggestions, WithoutALargeRegionTheThresholdHalvesDownToASixteenth)
{
    const Scene scene = colouredPlane([](int, int) { return openvdb::Vec3f(0.5f, 0.5f, 0.5f); });
    const GeodesicPartition partition(scene, GeodesicParams{});
    GeodesicSuggestionParams params;
    params.threshold = 0.02;
    params.radius = 0.03;
    params.minVoxels = kSurfaceVoxels; // only the untouched plane is that large
    GeodesicSuggester suggester(scene, partition, params);
    const std::optional<Suggestion> first = suggester.next();
    ASSERT_TRUE(first);
    EXPECT_NE(first->why.find("at least 0.02 "), std::string::npos) << first->why;
    suggester.cover(first->position);
    const std::optional<Suggestion> second = suggester.next();
    ASSERT_TRUE(second);
    EXPECT_NE(second->why.find("at least 0.00125 "), std::string::npos) << second->why;
    EXPECT_GT(second->voxels, kSurfaceVoxels - 200); // all but about the covered ball
}

TEST(GeodesicSuggestions, AddingSeedsGivesTheDistancesOfAFullDijkstra)
{
    Scene scene = colouredPlane([](int x, int y) { return openvdb::Vec3f(float((x / 7) & 1), float((y / 5) & 1), 0.3f); });
    paintUserLabels(scene, 1, 0.02, {Eigen::Vector3d(-0.2, -0.1, 0.0)});
    const GeodesicPartition partition(scene, GeodesicParams{});
    const std::vector<float> before = partition.distances(scene);
    std::vector<float> incremental = before;
    paintUserLabels(scene, 2, 0.02, {Eigen::Vector3d(0.15, 0.12, 0.0)});
    std::vector<uint32_t> seeds;
    for (auto it = scene.userLabel->cbeginValueOn(); it; ++it)
        if (int32_t n = 0; *it == 2 && partition.numbers().tree().probeValue(it.getCoord(), n)) seeds.push_back(uint32_t(n));
    ASSERT_FALSE(seeds.empty());
    partition.addSeeds(incremental, seeds);
    const std::vector<float> full = partition.distances(scene);
    ASSERT_EQ(incremental.size(), full.size());
    size_t lowered = 0;
    for (size_t i = 0; i < full.size(); ++i) {
        ASSERT_FLOAT_EQ(incremental[i], full[i]) << i;
        lowered += full[i] < before[i];
    }
    EXPECT_GT(lowered, 10 * seeds.size()); // beyond the new seeds themselves
    EXPECT_THROW(partition.addSeeds(incremental, {uint32_t(full.size())}), InputError);
}

TEST(GeodesicSuggestions, RefuseBadParameters)
{
    const Scene scene = twoColourPlane();
    for (const auto& set : std::vector<std::function<void(GeodesicSuggestionParams&)>>{
             [](GeodesicSuggestionParams& p) { p.threshold = 0.0; }, [](GeodesicSuggestionParams& p) { p.cap = 0.05; },
             [](GeodesicSuggestionParams& p) { p.radius = std::nan(""); }, [](GeodesicSuggestionParams& p) { p.cap = INFINITY; }}) {
        GeodesicSuggestionParams params;
        set(params);
        EXPECT_THROW(suggestGeodesicSpots(scene, GeodesicParams{}, params, 3), InputError);
    }
}
