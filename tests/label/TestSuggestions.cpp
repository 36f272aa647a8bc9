#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/Suggestions.h"
#include "vdbpaint/label/UserLabels.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;

namespace {

constexpr size_t kSurfaceVoxels = 60 * 60 * 3; // z = -1, 0, 1: |sdf| <= one voxel

/// Q certain of class 1 on every surface voxel, except x = 5..8, where class 1 leads class 2 by 0.6 to 0.4.
void setConfidentQ(Scene& scene)
{
    scene.labelQ = openvdb::Int64Grid::create(0);
    ClassDistribution unsure;
    unsure.classes = {1, 2, 0, 0};
    unsure.quanta = {153, 102, 0, 0};
    for (int x = -kPlaneHalfWidth; x < kPlaneHalfWidth; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y)
            for (int z = -1; z <= 1; ++z)
                scene.labelQ->tree().setValueOn(Coord(x, y, z), x >= 5 && x <= 8 ? unsure.pack() : ClassDistribution::certain(1));
}

} // namespace

TEST(Suggestions, NothingKnownSuggestsTheCentreOfTheSurface)
{
    const Scene scene = twoColourPlane();
    const std::vector<Suggestion> s = suggestPaintSpots(scene, SuggestionParams{}, 5);
    // One region, every surface voxel maximally uncertain; the edges of the plane are its border.
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].voxels, kSurfaceVoxels);
    EXPECT_DOUBLE_EQ(s[0].score, double(kSurfaceVoxels));
    EXPECT_EQ(s[0].ijk, Coord(-1, -1, 0));
    EXPECT_TRUE(s[0].position.eq(openvdb::Vec3d(-0.01, -0.01, 0.0)));
    EXPECT_NE(s[0].why.find("voxels from their edge"), std::string::npos) << s[0].why;
}

TEST(Suggestions, NoSpotWithinADabRadiusOfAUserLabel)
{
    Scene scene = twoColourPlane();
    paintUserLabels(scene, 1, 0.05, {Eigen::Vector3d(-0.01, -0.01, 0.0)});
    SuggestionParams params;
    params.radius = 0.05;
    const std::vector<Suggestion> s = suggestPaintSpots(scene, params, 5);
    ASSERT_FALSE(s.empty());
    for (const Suggestion& spot : s) EXPECT_GT((spot.position - openvdb::Vec3d(-0.01, -0.01, 0.0)).length(), 0.1 - 1e-9);
}

TEST(Suggestions, AreasFarFromEveryUserLabelAreUnknown)
{
    Scene scene = twoColourPlane();
    setConfidentQ(scene);
    paintUserLabels(scene, 1, 0.03, {Eigen::Vector3d(-0.25, 0.0, 0.0)});
    SuggestionParams params;
    params.unpainted = 0.2;
    const std::vector<Suggestion> s = suggestPaintSpots(scene, params, 5);
    ASSERT_FALSE(s.empty());
    EXPECT_GT(s[0].ijk.x(), 0); // the right half, far from the only user label
    EXPECT_GT(s[0].voxels, 720u); // more than the uncertain strip alone
}

TEST(Suggestions, SmallMarginsAndForestDisagreementAreUncertain)
{
    Scene scene = twoColourPlane();
    setConfidentQ(scene);
    SuggestionParams params;
    params.unpainted = 0.0; // no user labels here: the whole plane would be unpainted
    // Without a forest: only the strip x = 5..8 (uncertainty 1 - 0.2 = 0.8) is suggested.
    std::vector<Suggestion> s = suggestPaintSpots(scene, params, 5);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].voxels, 4u * 60u * 3u);
    EXPECT_NEAR(s[0].score, 0.8 * 720, 1.0);
    EXPECT_GE(s[0].ijk.x(), 5);
    EXPECT_LE(s[0].ijk.x(), 8);
    // A forest that says class 2 on x < -20: that region (1800 voxels, all at 1) comes first.
    scene.forestLabel = scene.createLabelGrid("forest_label");
    for (int x = -kPlaneHalfWidth; x < -20; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y)
            for (int z = -1; z <= 1; ++z) scene.forestLabel->tree().setValueOn(Coord(x, y, z), 2);
    s = suggestPaintSpots(scene, params, 5);
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].voxels, 1800u);
    EXPECT_LT(s[0].ijk.x(), -20);
    EXPECT_EQ(suggestPaintSpots(scene, SuggestionParams{}, 1).size(), 1u);
    // Above the strip's uncertainty, only the forest's region remains.
    SuggestionParams strict;
    strict.threshold = 0.9;
    EXPECT_EQ(suggestPaintSpots(scene, strict, 5).size(), 1u);
}

TEST(Suggestions, RejectsBadParameters)
{
    const Scene scene = twoColourPlane();
    for (const double threshold : {0.0, -0.5, 1.5}) {
        SuggestionParams p;
        p.threshold = threshold;
        EXPECT_THROW(suggestPaintSpots(scene, p, 1), InputError) << threshold;
    }
    SuggestionParams p;
    p.radius = 0;
    EXPECT_THROW(suggestPaintSpots(scene, p, 1), InputError);
}
