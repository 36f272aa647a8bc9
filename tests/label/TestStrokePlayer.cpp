// The lines of a session log applied one at a time: a drag limits its paint to what its camera
// saw and undoes as one step, undo and redo move the steps, a save ends the history, a labels
// line sets voxels outside it.
#include "../session/SessionFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/StrokePlayer.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sstream>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// The lines of @a text, a session log's body, against the slab's classes.
std::vector<Stroke> lines(const std::string& text)
{
    std::istringstream in(text);
    return parseStrokes(in, "log", slabScene().classes, ".");
}


size_t labelled(const Scene& scene) { return scene.userLabel ? scene.userLabel->activeVoxelCount() : 0; }

/// Whether any user label lies on the slab's back face (index z >= 2).
bool backFacePainted(const Scene& scene)
{
    if (!scene.userLabel) return false;
    for (auto it = scene.userLabel->cbeginValueOn(); it; ++it)
        if (it.getCoord().z() >= 2) return true;
    return false;
}

struct Player {
    Scene scene = slabScene();
    MeanFieldSolver solver{scene, MeanFieldParams{}};
    EditHistory history;
    StrokePlayer player{scene, solver, history};
    void play(const std::string& text)
    {
        for (const Stroke& s : lines(text)) player.apply(s);
    }
};

} // namespace

TEST(StrokePlayer, ADragPaintsOnlyWhatItsCameraSawAndAPlainPaintLineEverything)
{
    // Through the slab (3 voxels thick) with a 5 cm brush: both faces are within reach.
    const std::string paint = "paint 2 0.05 0 0 0.01 0.05 0 0.01\n";
    Player dragged;
    dragged.play(slabDragLine() + paint);
    EXPECT_GT(labelled(dragged.scene), 0u);
    EXPECT_FALSE(backFacePainted(dragged.scene)) << "the drag's camera does not see the back face";
    Player plain;
    plain.play(paint);
    EXPECT_TRUE(backFacePainted(plain.scene)) << "a strokes file's paint line paints every surface voxel in reach";
}

TEST(StrokePlayer, TheLinesOfADragUndoAsOneStepAndRedoAsOne)
{
    Player p;
    p.play(slabDragLine() + "paint 1 0.03 -0.2 0 0\npaint 1 0.03 -0.2 0 0 -0.1 0 0\n" + slabDragLine() +
           "paint 2 0.03 0.2 0 0\n");
    EXPECT_EQ(p.history.undoCount(), 2u);
    const size_t both = labelled(p.scene);
    p.play("undo\n");
    const size_t first = labelled(p.scene);
    EXPECT_LT(first, both);
    p.play("undo\n");
    EXPECT_EQ(labelled(p.scene), 0u) << "the first drag's two lines undo together";
    p.play("redo\nredo\n");
    EXPECT_EQ(labelled(p.scene), both);
    // Outside a drag every line is a step of its own.
    p.play("erase 0.03 -0.2 0 0\nerase 0.03 0.2 0 0\n");
    EXPECT_EQ(p.history.undoCount(), 4u);
}

TEST(StrokePlayer, ASaveEndsTheHistoryAndALabelsLineSetsVoxelsOutsideIt)
{
    Player p;
    p.play(slabDragLine() + "paint 1 0.03 -0.2 0 0\nsave out.vdb\n");
    EXPECT_EQ(p.history.undoCount(), 0u);
    try {
        p.play("undo\n");
        ADD_FAILURE() << "an undo past a save was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("log:1: undo with nothing to undo"), std::string::npos) << e.what();
    }
    const size_t before = labelled(p.scene);
    const openvdb::Coord painted = p.scene.userLabel->cbeginValueOn().getCoord();
    p.play(fmt::format("labels {} {} {} 0 5 5 0 2\n", painted.x(), painted.y(), painted.z()));
    EXPECT_EQ(labelled(p.scene), before);
    EXPECT_FALSE(p.scene.userLabel->tree().isValueOn(painted));
    EXPECT_EQ(p.scene.userLabel->tree().getValue(openvdb::Coord(5, 5, 0)), 2);
    EXPECT_EQ(p.history.undoCount(), 0u);
}

TEST(StrokePlayer, AClassLineAddsTheClassAndOneThatDisagreesIsAnError)
{
    Player p;
    p.play("class 7 lamp 1 2 3\nclass 7 lamp 1 2 3\n");
    ASSERT_NE(p.scene.classes.find(7), nullptr);
    EXPECT_EQ(p.scene.classes.find(7)->name, "lamp");
    Stroke clash;
    clash.kind = Stroke::Kind::AddClass;
    clash.classId = 1;
    clash.text = "table";
    clash.source = "log";
    clash.line = 4;
    EXPECT_THROW(p.player.apply(clash), InputError);
}
