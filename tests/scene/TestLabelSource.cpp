// The provenance of the labels (scene/LabelSource.h) on small grids: the rule per voxel, an
// update after an operation (changed labels take its origin, the others keep theirs), the
// derivation for volumes without label_source, the counts, saving and the volume check.
#include "../TestData.h"

#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
using openvdb::Coord;

namespace {

/// A scene of one sdf voxel and two classes, with a label grid (no user labels yet).
Scene labelledScene()
{
    Scene scene(0.01, 0.04);
    scene.sdf->tree().setValueOn(Coord(0, 0, 0), 0.0f);
    scene.classes.add("chair");
    scene.classes.add("table");
    scene.label = scene.createLabelGrid("label");
    return scene;
}

LabelSource sourceAt(const Scene& scene, const Coord& ijk)
{
    EXPECT_TRUE(scene.labelSource && scene.labelSource->tree().isValueOn(ijk)) << ijk;
    return static_cast<LabelSource>(scene.labelSource->tree().getValue(ijk));
}

} // namespace

TEST(LabelSource, TheRuleForOneVoxel)
{
    using S = LabelSource;
    // Unlabelled: none, whatever the user painted or the voxel was before.
    EXPECT_EQ(labelSourceOf(0, 0, 3, S::Forest, S::Propagated), S::None);
    EXPECT_EQ(labelSourceOf(0, 2, 0, S::None, S::Forest), S::None);
    // The label the user painted: painted, whatever the operation.
    EXPECT_EQ(labelSourceOf(2, 2, 0, S::None, S::Forest), S::Painted);
    EXPECT_EQ(labelSourceOf(2, 2, 2, S::Propagated, S::Forest), S::Painted);
    // Changed by the operation: its origin.
    EXPECT_EQ(labelSourceOf(2, 0, 1, S::Propagated, S::Forest), S::Forest);
    EXPECT_EQ(labelSourceOf(2, 0, 0, S::None, S::Propagated), S::Propagated);
    // Left as it was: the earlier propagated or forest source stays.
    EXPECT_EQ(labelSourceOf(2, 0, 2, S::Propagated, S::Forest), S::Propagated);
    EXPECT_EQ(labelSourceOf(2, 0, 2, S::Forest, S::Propagated), S::Forest);
    // Painted before, the paint erased (or another class painted over it), the label the same:
    // not the user's any more, so the operation's.
    EXPECT_EQ(labelSourceOf(2, 0, 2, S::Painted, S::Forest), S::Forest);
    EXPECT_EQ(labelSourceOf(2, 1, 2, S::Painted, S::Propagated), S::Propagated);
}

// Voxels in three leaves: a painted, b and c spread by mean-field, d unlabelled; then a "forest"
// operation changes c, labels d and leaves b; then the paint at a is erased.
TEST(LabelSource, AnUpdateGivesChangedLabelsTheOperationsOriginAndKeepsTheRest)
{
    Scene scene = labelledScene();
    const Coord a(0, 0, 0), b(1, 0, 0), c(20, 0, 0), d(-30, 5, 5);
    LabelSourceTracker tracker(scene);
    scene.userLabel = scene.createLabelGrid("user_label");
    scene.userLabel->tree().setValueOn(a, 1);
    scene.label->tree().setValueOn(a, 1);
    scene.label->tree().setValueOn(b, 1);
    scene.label->tree().setValueOn(c, 2);
    scene.label->tree().setValueOn(d, 0);
    tracker.update(scene, LabelSource::Propagated);
    ASSERT_TRUE(scene.labelSource);
    EXPECT_EQ(scene.labelSource->getName(), "label_source");
    EXPECT_EQ(scene.labelSource->activeVoxelCount(), scene.label->activeVoxelCount());
    EXPECT_EQ(sourceAt(scene, a), LabelSource::Painted);
    EXPECT_EQ(sourceAt(scene, b), LabelSource::Propagated);
    EXPECT_EQ(sourceAt(scene, c), LabelSource::Propagated);
    EXPECT_EQ(sourceAt(scene, d), LabelSource::None);

    scene.label->tree().setValueOn(c, 1);
    scene.label->tree().setValueOn(d, 2);
    tracker.update(scene, LabelSource::Forest);
    EXPECT_EQ(sourceAt(scene, a), LabelSource::Painted);
    EXPECT_EQ(sourceAt(scene, b), LabelSource::Propagated) << "left as it was";
    EXPECT_EQ(sourceAt(scene, c), LabelSource::Forest);
    EXPECT_EQ(sourceAt(scene, d), LabelSource::Forest);

    scene.userLabel->tree().setValueOff(a, 0);
    tracker.update(scene, LabelSource::Propagated);
    EXPECT_EQ(sourceAt(scene, a), LabelSource::Propagated) << "no longer painted, the label spread back";
    EXPECT_EQ(sourceAt(scene, c), LabelSource::Forest) << "only changes since the last update count";
    const LabelSourceCounts n = countLabelSources(*scene.labelSource);
    EXPECT_EQ(n.of(LabelSource::Painted), 0u);
    EXPECT_EQ(n.of(LabelSource::Propagated), 2u);
    EXPECT_EQ(n.of(LabelSource::Forest), 2u);
    EXPECT_EQ(n.of(LabelSource::None), 0u);
}

// An active tile of "label" (a leaf's worth of class 2) is derived voxel by voxel.
TEST(LabelSource, AVolumeWithoutItIsDerivedForestWhenItWasPredicted)
{
    Scene scene = labelledScene();
    scene.userLabel = scene.createLabelGrid("user_label");
    scene.userLabel->tree().setValueOn(Coord(0, 0, 0), 1);
    scene.label->tree().setValueOn(Coord(0, 0, 0), 1);
    scene.label->tree().setValueOn(Coord(1, 0, 0), 0);
    scene.label->tree().addTile(1, Coord(64, 0, 0), 2, true);
    Scene propagated = scene;
    ensureLabelSource(propagated);
    LabelSourceCounts n = countLabelSources(*propagated.labelSource);
    EXPECT_EQ(n.of(LabelSource::Painted), 1u);
    EXPECT_EQ(n.of(LabelSource::Propagated), 512u);
    EXPECT_EQ(n.of(LabelSource::Forest), 0u);
    EXPECT_EQ(n.of(LabelSource::None), 1u);
    EXPECT_EQ(describeLabelSources(n), "painted 1, propagated 512, forest 0, none 1");

    Scene predicted = scene;
    predicted.forestLabel = scene.createLabelGrid("forest_label");
    ensureLabelSource(predicted);
    n = countLabelSources(*predicted.labelSource);
    EXPECT_EQ(n.of(LabelSource::Forest), 512u);
    EXPECT_EQ(n.of(LabelSource::Propagated), 0u);
    EXPECT_EQ(legacyOrigin(predicted), LabelSource::Forest);
    EXPECT_EQ(legacyOrigin(scene), LabelSource::Propagated);
}

TEST(LabelSource, CountsTilesAndValuesOutsideTheFourSources)
{
    openvdb::Int32Grid grid(0);
    grid.tree().setValueOn(Coord(0, 0, 0), 1);
    grid.tree().setValueOn(Coord(1, 0, 0), 3);
    grid.tree().setValueOn(Coord(2, 0, 0), 7);
    grid.tree().setValueOn(Coord(3, 0, 0), -1);
    grid.tree().setValueOff(Coord(4, 0, 0), 2); // inactive: not counted
    grid.tree().addTile(1, Coord(64, 0, 0), 2, true);
    const LabelSourceCounts n = countLabelSources(grid);
    EXPECT_EQ(n.of(LabelSource::Painted), 1u);
    EXPECT_EQ(n.of(LabelSource::Propagated), 512u);
    EXPECT_EQ(n.of(LabelSource::Forest), 1u);
    EXPECT_EQ(n.invalid, 2u);
    EXPECT_EQ(describeLabelSources(n), "painted 1, propagated 512, forest 1, none 0, 2 invalid");
}

TEST(LabelSource, SavedAndLoadedWithTheOtherGridsAndDerivedOnSaveWhenMissing)
{
    TempDir tmp;
    Scene scene = labelledScene();
    scene.label->tree().setValueOn(Coord(0, 0, 0), 2);
    scene.save(tmp.path / "derived.vdb");
    const Scene derived = Scene::load(tmp.path / "derived.vdb");
    ASSERT_TRUE(derived.labelSource) << "a volume with labels is saved with their provenance";
    EXPECT_EQ(sourceAt(derived, Coord(0, 0, 0)), LabelSource::Propagated);
    EXPECT_FALSE(scene.labelSource) << "saving does not change the scene";

    scene.labelSource = scene.createLabelGrid("label_source");
    scene.labelSource->tree().setValueOn(Coord(0, 0, 0), int32_t(LabelSource::Forest));
    scene.save(tmp.path / "kept.vdb");
    const Scene kept = Scene::load(tmp.path / "kept.vdb");
    EXPECT_EQ(sourceAt(kept, Coord(0, 0, 0)), LabelSource::Forest);
    EXPECT_EQ(kept.labelSource->transform(), *kept.transform());

    Scene bare(0.01, 0.04);
    bare.sdf->tree().setValueOn(Coord(0, 0, 0), 0.0f);
    bare.save(tmp.path / "bare.vdb");
    EXPECT_FALSE(Scene::load(tmp.path / "bare.vdb").labelSource) << "no labels, no provenance";
}

TEST(LabelSource, TheVolumeCheckRefusesValuesOutsideTheSourcesAndOtherTypes)
{
    Scene scene = labelledScene();
    scene.label->tree().setValueOn(Coord(0, 0, 0), 1);
    scene.labelSource = scene.createLabelGrid("label_source");
    scene.labelSource->tree().setValueOn(Coord(0, 0, 0), 2);
    openvdb::MetaMap meta;
    openvdb::GridPtrVec grids{scene.sdf, scene.weight, scene.color, scene.label, scene.labelSource};
    EXPECT_TRUE(volumeProblems(grids, meta).empty());
    scene.labelSource->tree().setValueOn(Coord(1, 0, 0), 4);
    std::vector<std::string> problems = volumeProblems(grids, meta);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("grid 'label_source': 1 active voxels are label sources outside 0..3"), std::string::npos) << problems[0];

    openvdb::FloatGrid::Ptr wrong = openvdb::FloatGrid::create(0.0f);
    wrong->setName("label_source");
    wrong->setTransform(scene.transform());
    grids.back() = wrong;
    problems = volumeProblems(grids, meta);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("grid 'label_source' holds float values, expected int32"), std::string::npos) << problems[0];
}
