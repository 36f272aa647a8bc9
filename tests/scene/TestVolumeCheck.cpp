#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbpaint;

namespace {

/// A small labelled scene: a plane of observed voxels, a class table of three classes.
Scene planeScene()
{
    Scene scene(0.02, 0.08);
    for (int x = 0; x < 16; ++x)
        for (int y = 0; y < 16; ++y) {
            const openvdb::Coord c(x, y, 0);
            scene.sdf->tree().setValueOn(c, 0.01f);
            scene.weight->tree().setValueOn(c, 2.0f);
            scene.color->tree().setValueOn(c, openvdb::Vec3f(0.5f));
        }
    scene.classes.add("floor");
    scene.classes.add("wall");
    scene.label = scene.createLabelGrid("label");
    scene.label->tree().setValueOn(openvdb::Coord(1, 1, 0), 2);
    return scene;
}

openvdb::GridPtrVec gridsOf(const Scene& s)
{
    openvdb::GridPtrVec grids{s.sdf, s.weight, s.color};
    if (s.label) grids.push_back(s.label);
    if (s.labelQ) grids.push_back(s.labelQ);
    return grids;
}

/// The problems of @a s, with its class table (and optionally a checksum) as metadata.
std::vector<std::string> problemsOf(const Scene& s, const std::string& checksum = "")
{
    openvdb::MetaMap meta;
    meta.insertMeta("vdbpaint_classes", openvdb::StringMetadata(s.classes.toText()));
    if (!checksum.empty()) meta.insertMeta("vdbpaint_checksum", openvdb::StringMetadata(checksum));
    return volumeProblems(gridsOf(s), meta);
}

/// Whether one of @a problems contains @a text.
bool mentions(const std::vector<std::string>& problems, const std::string& text)
{
    for (const std::string& p : problems)
        if (p.find(text) != std::string::npos) return true;
    return false;
}

} // namespace

TEST(VolumeCheck, ACleanSceneHasNoProblems)
{
    const Scene s = planeScene();
    EXPECT_TRUE(problemsOf(s).empty());
    EXPECT_TRUE(problemsOf(s, volumeChecksum(gridsOf(s))).empty());
}

TEST(VolumeCheck, NonFiniteAndNegativeValuesAreFoundPerGrid)
{
    Scene s = planeScene();
    s.sdf->tree().setValueOn(openvdb::Coord(3, 3, 0), std::nanf(""));
    s.sdf->tree().setValueOn(openvdb::Coord(4, 3, 0), INFINITY);
    s.weight->tree().setValueOn(openvdb::Coord(3, 3, 0), -1.0f);
    s.color->tree().setValueOn(openvdb::Coord(5, 3, 0), openvdb::Vec3f(0.0f, std::nanf(""), 0.0f));
    const auto p = problemsOf(s);
    EXPECT_TRUE(mentions(p, "grid 'sdf': 2 active voxels are NaN or infinite (the first at index (3, 3, 0))"));
    EXPECT_TRUE(mentions(p, "grid 'weight': 1 active voxels are negative"));
    EXPECT_TRUE(mentions(p, "grid 'color': 1 active voxels are NaN"));
}

TEST(VolumeCheck, TransformsMustBeUniformAxisAlignedAndShared)
{
    Scene s = planeScene();
    auto rotated = openvdb::math::Transform::createLinearTransform(0.02);
    rotated->preRotate(0.5, openvdb::math::X_AXIS);
    s.sdf->setTransform(rotated);
    EXPECT_TRUE(mentions(problemsOf(s), "grid 'sdf' has a rotated"));
    EXPECT_TRUE(mentions(problemsOf(s), "grid 'weight' has another transform"));
    // Any translation is honoured (a half-voxel offset here); only sharing it is required.
    auto shifted = openvdb::math::Transform::createLinearTransform(0.02);
    shifted->postTranslate(openvdb::Vec3d(0.01, 0, 0));
    for (const openvdb::GridBase::Ptr& g : gridsOf(s)) g->setTransform(shifted);
    EXPECT_TRUE(problemsOf(s).empty());
    s.label->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
    EXPECT_TRUE(mentions(problemsOf(s), "grid 'label' has another transform"));
    openvdb::Mat4d stretched = openvdb::Mat4d::identity();
    stretched.preScale(openvdb::Vec3d(0.02, 0.03, 0.02));
    s.sdf->setTransform(openvdb::math::Transform::createLinearTransform(stretched));
    EXPECT_TRUE(mentions(problemsOf(s), "non-uniform voxels"));
}

TEST(VolumeCheck, LabelsMustBeInTheClassTableAndQWellFormed)
{
    Scene s = planeScene();
    s.label->tree().setValueOn(openvdb::Coord(2, 2, 0), 9);
    s.labelQ = openvdb::Int64Grid::create(0);
    s.labelQ->setName("label_q");
    s.labelQ->setTransform(s.transform());
    ClassDistribution overfull;
    overfull.classes = {1, 2, 0, 0};
    overfull.quanta = {200, 200, 0, 0};
    s.labelQ->tree().setValueOn(openvdb::Coord(1, 1, 0), overfull.pack());
    s.labelQ->tree().setValueOn(openvdb::Coord(2, 1, 0), ClassDistribution::certain(40));
    const auto p = problemsOf(s);
    EXPECT_TRUE(mentions(p, "grid 'label': 1 active voxels are classes missing from the class table"));
    EXPECT_TRUE(mentions(p, "grid 'label_q': 2 active voxels are not a well-formed distribution"));
}

TEST(VolumeCheck, WrongValueTypesAreNamed)
{
    Scene s = planeScene();
    auto intWeight = openvdb::Int32Grid::create(0);
    intWeight->setName("weight");
    intWeight->setTransform(s.transform());
    openvdb::MetaMap meta;
    const auto p = volumeProblems({s.sdf, intWeight, s.color}, meta);
    EXPECT_TRUE(mentions(p, "grid 'weight' holds int32 values, expected float"));
    EXPECT_EQ(volumeProblems({s.weight}, meta).front(), "not a vdbpaint scene (no grid named 'sdf')");
}

TEST(VolumeCheck, TheChecksumFindsAChangedVoxelOrAMissingGrid)
{
    Scene s = planeScene();
    const std::string checksum = volumeChecksum(gridsOf(s));
    s.weight->tree().setValueOn(openvdb::Coord(7, 7, 0), 2.5f);
    EXPECT_TRUE(mentions(problemsOf(s, checksum), "grid 'weight' is damaged"));
    s.weight->tree().setValueOn(openvdb::Coord(7, 7, 0), 2.0f);
    EXPECT_TRUE(problemsOf(s, checksum).empty()) << "the same voxels, the same checksum";
    s.weight->tree().setValueOff(openvdb::Coord(7, 7, 0));
    EXPECT_TRUE(mentions(problemsOf(s, checksum), "grid 'weight' is damaged")) << "a voxel switched off";
    s.label.reset();
    EXPECT_TRUE(mentions(problemsOf(s, checksum), "grid 'label' was written with the file but is missing"));
}
