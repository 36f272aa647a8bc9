#include "../TestData.h"
#include "SessionFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/SegmentPaint.h"
#include "vdbpaint/render/SurfaceView.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/session/PaintSession.h"

#include <gtest/gtest.h>

#include <thread>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

Stroke paintAt(int classId, std::vector<Eigen::Vector3d> points, double radius = 0.03)
{
    Stroke s;
    s.kind = Stroke::Kind::Paint;
    s.classId = classId;
    s.radius = radius;
    s.points = std::move(points);
    return s;
}

/// The MPM class of Q at a front-face voxel, -1 when Q lists nothing.
int qClass(const Scene& scene, int x, int y)
{
    return ClassDistribution::unpack(scene.labelQ->tree().getValue(openvdb::Coord(x, y, 0))).top();
}

/// Ticks until @a done or @a seconds pass.
template <typename Done>
bool tickUntil(PaintSession& session, Done done, double seconds = 60.0)
{
    const auto start = std::chrono::steady_clock::now();
    while (!done()) {
        session.tick(20.0);
        if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > seconds) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
}

} // namespace

TEST(PaintSession, AStrokeSpreadsOverTheTicksAndUndoesAsOneDrag)
{
    PaintSession session(slabScene(), SessionParams{});
    EXPECT_FALSE(session.unsaved());
    ASSERT_TRUE(session.applyStroke(paintAt(2, {{0.2, 0.0, 0.0}})));
    // One drag in two segments: they undo together.
    ASSERT_TRUE(session.applyStroke(paintAt(1, {{-0.2, 0.0, 0.0}})));
    ASSERT_TRUE(session.applyStroke(paintAt(1, {{-0.2, 0.0, 0.0}, {-0.2, 0.1, 0.0}}), {}, true));
    EXPECT_EQ(session.undoCount(), 2u);
    EXPECT_TRUE(session.unsaved());
    ASSERT_TRUE(tickUntil(session, [&] { return qClass(session.scene(), -35, -30) == 1; }));
    // Each class stops at the colour edge (x = 0).
    while (session.tick(50.0).steps > 0) {}
    EXPECT_EQ(qClass(session.scene(), 10, 0), 2);
    EXPECT_EQ(qClass(session.scene(), -10, 0), 1);

    const size_t bothStrokes = session.scene().userLabel->activeVoxelCount();
    ASSERT_TRUE(session.undo());
    const size_t firstStroke = session.scene().userLabel->activeVoxelCount();
    EXPECT_LT(firstStroke, bothStrokes);
    for (auto it = session.scene().userLabel->cbeginValueOn(); it; ++it) EXPECT_EQ(*it, 2) << "the whole drag is undone";
    while (session.tick(50.0).steps > 0) {}
    EXPECT_NE(qClass(session.scene(), -35, -30), 1) << "undo also takes back what the stroke spread";
    ASSERT_TRUE(session.redo());
    EXPECT_EQ(session.scene().userLabel->activeVoxelCount(), bothStrokes);
    EXPECT_FALSE(session.redo());
}

TEST(PaintSession, AnEditOfAnotherKindSpreadsAndUndoesAsAStroke)
{
    Scene scene = slabScene();
    // One segment: the front face's red half.
    scene.segment = scene.createLabelGrid("segment");
    for (int x = -kSlabHalfWidth; x < 0; ++x)
        for (int y = -kSlabHalfWidth; y < kSlabHalfWidth; ++y) scene.segment->tree().setValueOn(openvdb::Coord(x, y, 0), 7);
    PaintSession session(std::move(scene), SessionParams{});
    EXPECT_FALSE(session.applyEdit([](Scene& s) { return paintSegments(s, 1, {}); })) << "an empty edit is not recorded";
    ASSERT_TRUE(session.applyEdit([](Scene& s) { return paintSegments(s, 1, {7}); }));
    EXPECT_EQ(session.undoCount(), 1u);
    EXPECT_TRUE(session.unsaved());
    EXPECT_EQ(session.scene().userLabel->activeVoxelCount(), size_t(kSlabHalfWidth) * 2 * kSlabHalfWidth);
    // The solver was told: Q follows the painted voxels.
    ASSERT_TRUE(tickUntil(session, [&] { return qClass(session.scene(), -38, 30) == 1; }));
    EXPECT_THROW(session.applyEdit([](Scene& s) { return paintSegments(s, 0, {7}); }), InputError);
    ASSERT_TRUE(session.undo());
    EXPECT_EQ(session.scene().userLabel->activeVoxelCount(), 0u);
}

TEST(PaintSession, AFocusedTickLeavesFarLeavesForLater)
{
    PaintSession session(slabScene(), SessionParams{});
    ASSERT_TRUE(session.applyStroke(paintAt(2, {{0.3, 0.3, 0.0}})));
    // Focused on the far corner, nothing near the stroke is computed...
    const TickReport far = session.tick(50.0, Eigen::Vector3d(-0.39, -0.39, 0.0));
    EXPECT_EQ(far.changedLabels, 0u);
    EXPECT_NE(qClass(session.scene(), 30, 30), 2);
    // ...and it is still scheduled: an unfocused tick does it.
    const TickReport near = session.tick(50.0);
    EXPECT_GT(near.changedLabels, 0u);
    EXPECT_EQ(qClass(session.scene(), 30, 30), 2);
}

TEST(PaintSession, StepsTooLongForTheBudgetAreSlicedAndStillConverge)
{
    const auto run = [](double budgetMs, int fromTick, size_t* mostLeaves) {
        auto session = std::make_unique<PaintSession>(slabScene(), SessionParams{});
        session->applyStroke(paintAt(1, {{-0.2, 0.0, 0.0}}));
        session->applyStroke(paintAt(2, {{0.2, 0.0, 0.0}}));
        *mostLeaves = 0;
        int idle = 0;
        for (int i = 0; i < 5000 && idle < 200; ++i) {
            const TickReport r = session->tick(budgetMs);
            idle = r.steps ? 0 : idle + 1;
            if (i >= fromTick) *mostLeaves = std::max(*mostLeaves, r.leavesVisited);
        }
        EXPECT_EQ(idle, 200) << "converged: no step left to run";
        return session;
    };
    size_t wholeLeaves = 0, slicedLeaves = 0;
    const auto whole = run(1000.0, 0, &wholeLeaves);
    const auto sliced = run(1e-4, 21, &slicedLeaves); // every step is "too long": the slabs multiply
    EXPECT_LT(slicedLeaves, wholeLeaves) << "sliced ticks visit part of the band";
    // Where the two fronts meet inside one colour, the class that arrives first keeps the voxels
    // (nothing in a uniform region pushes the boundary back), and slicing changes the order in
    // which voxels are reached: the results agree away from there, not voxel for voxel.
    for (const auto& [x, y] : {std::pair{-35, -30}, {-30, 30}, {35, 30}, {30, -30}})
        EXPECT_EQ(qClass(sliced->scene(), x, y), qClass(whole->scene(), x, y)) << x << "," << y;
    size_t same = 0, total = 0;
    for (int x = -kSlabHalfWidth; x < kSlabHalfWidth; ++x)
        for (int y = -kSlabHalfWidth; y < kSlabHalfWidth; ++y, ++total) same += qClass(sliced->scene(), x, y) == qClass(whole->scene(), x, y);
    EXPECT_GT(double(same) / double(total), 0.85) << same << " of " << total << " front-face voxels agree";
}

TEST(PaintSession, SavesAtomicallyWithLabels)
{
    TempDir dir;
    PaintSession session(slabScene(), SessionParams{});
    const SurfaceView view(session.scene(), slabCamera(), slabPose());
    ASSERT_TRUE(session.applyStroke(paintAt(1, {*view.pick(40, 60)}), view.visibleVoxels(session.scene())));
    while (session.tick(50.0).steps > 0) {}
    session.save(dir.path / "auto.vdb", true);
    EXPECT_TRUE(session.unsaved()) << "an autosave does not count as saving";
    session.save(dir.path / "s.vdb");
    EXPECT_FALSE(session.unsaved());
    const Scene back = Scene::load(dir.path / "s.vdb");
    ASSERT_TRUE(back.userLabel && back.label && back.labelQ);
    EXPECT_EQ(back.userLabel->activeVoxelCount(), session.scene().userLabel->activeVoxelCount());
    EXPECT_EQ(back.label->tree().getValue(openvdb::Coord(-20, 0, 0)), 1);
    for (const auto& entry : std::filesystem::directory_iterator(dir.path))
        EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST(PaintSession, TrainsInTheBackgroundThenPredictsWhatNobodyPainted)
{
    SessionParams params;
    params.up = Eigen::Vector3f(0, 0, -1); // the slab's front face looks to -z
    params.forest.trees = 4;
    params.perClass = 300;
    params.labelRefreshSeconds = 0.5;
    PaintSession session(slabScene(), params);
    EXPECT_NE(session.setMode(SessionMode::Predict).find("train first"), std::string::npos);
    // A dab on each half; mean-field spreads them over their halves, the forest learns from that.
    ASSERT_TRUE(session.applyStroke(paintAt(1, {{-0.3, -0.3, 0.0}}, 0.02)));
    ASSERT_TRUE(session.applyStroke(paintAt(2, {{0.3, 0.3, 0.0}}, 0.02)));
    // Mean-field runs to convergence first, so that training sees the same labels however fast
    // the machine.
    while (session.tick(50.0).steps > 0) {}
    EXPECT_NE(session.setMode(SessionMode::Train).find("2 classes"), std::string::npos);
    ASSERT_TRUE(tickUntil(session, [&] { return session.trainingUpdates() >= 3; })) << "training never published";
    EXPECT_GT(session.trainingSamples(), 0u);
    session.setMode(SessionMode::Predict);
    ASSERT_TRUE(tickUntil(session, [&] { return session.predictionsApplied() >= 1; })) << "no prediction arrived";
    ASSERT_TRUE(session.scene().forestLabel);
    // The forest tells the halves apart by colour, far from the dabs.
    EXPECT_EQ(session.scene().forestLabel->tree().getValue(openvdb::Coord(-35, 35, 0)), 1);
    EXPECT_EQ(session.scene().forestLabel->tree().getValue(openvdb::Coord(35, -35, 0)), 2);
}

// Provenance in a session: the dabs and what mean-field spreads from them over the slab are
// painted and propagated; after training, the labels a prediction changes in predict mode are
// forest, the others keep their source; a save writes the grid.
TEST(PaintSession, KeepsTheProvenanceOfItsLabelsPerMode)
{
    TempDir dir;
    SessionParams params;
    params.up = Eigen::Vector3f(0, 0, -1);
    params.forest.trees = 4;
    params.perClass = 300;
    PaintSession session(slabScene(), params);
    ASSERT_TRUE(session.applyStroke(paintAt(1, {{-0.3, -0.3, 0.0}}, 0.03)));
    ASSERT_TRUE(session.applyStroke(paintAt(2, {{0.3, 0.3, 0.0}}, 0.03)));
    while (session.tick(50.0).steps > 0) {}
    session.updateLabelSources();
    const Scene& scene = session.scene();
    ASSERT_TRUE(scene.labelSource);
    const LabelSourceCounts painted = countLabelSources(*scene.labelSource);
    EXPECT_GT(painted.of(LabelSource::Painted), 0u);
    EXPECT_GT(painted.of(LabelSource::Propagated), painted.of(LabelSource::Painted)) << describeLabelSources(painted);
    EXPECT_EQ(painted.of(LabelSource::Forest), 0u);
    const openvdb::Int32Grid::Ptr labelsBefore = scene.label->deepCopy();
    const openvdb::Int32Grid::Ptr sourcesBefore = scene.labelSource->deepCopy();

    session.setMode(SessionMode::Train);
    ASSERT_TRUE(tickUntil(session, [&] { return session.trainingUpdates() >= 3; })) << "training never published";
    session.setMode(SessionMode::Predict);
    ASSERT_TRUE(tickUntil(session, [&] { return session.predictionsApplied() >= 1; })) << "no prediction arrived";
    while (session.tick(50.0).steps > 0) {}
    session.save(dir.path / "s.vdb");
    const Scene saved = Scene::load(dir.path / "s.vdb");
    ASSERT_TRUE(saved.labelSource);
    const LabelSourceCounts after = countLabelSources(*saved.labelSource);
    EXPECT_GT(after.of(LabelSource::Forest), 0u) << "the forest changes some labels: " << describeLabelSources(after);
    EXPECT_GT(after.of(LabelSource::Propagated), 0u) << "and agrees with the others";
    EXPECT_EQ(after.of(LabelSource::Painted), painted.of(LabelSource::Painted)) << "the dabs stay the user's";
    const auto label0 = labelsBefore->getConstAccessor();
    const auto source0 = sourcesBefore->getConstAccessor();
    const auto source = saved.labelSource->getConstAccessor();
    size_t wrong = 0;
    for (auto it = saved.label->cbeginValueOn(); it; ++it) {
        const int32_t s = source.getValue(it.getCoord()), was = source0.getValue(it.getCoord());
        const bool changed = label0.getValue(it.getCoord()) != *it;
        if (was == int32_t(LabelSource::Painted)) wrong += s != was;
        else if (*it != 0) wrong += changed ? s != int32_t(LabelSource::Forest) : s != was;
    }
    EXPECT_EQ(wrong, 0u);
}

TEST(PaintSession, ModeNamesParseAndBadOnesAreErrors)
{
    EXPECT_EQ(parseMode("train"), SessionMode::Train);
    EXPECT_STREQ(modeName(SessionMode::Predict), "predict");
    EXPECT_THROW(parseMode("paint"), InputError);
}
