// A simulated labelling session on a real scan: ScanNet scene0001_00 (the 50,000-point subsample
// of the shared scannet-rooms set) imported at 2 cm, two rounds of the corrective user.
#include "../TestData.h"

#include "vdbpaint/eval/SimulatedSession.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/ScanImport.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

const char* kSessionScan = "scannet-rooms/scene0001_00.labels.ply";

Scene importRoom()
{
    Scene scene = importScan(readPly(sharedData() / kSessionScan), ImportParams{});
    scene.classes = ClassTable::read(sharedData() / "scannet-rooms" / "nyu40-classes.txt");
    return scene;
}

} // namespace

TEST(ScanNetSession, CorrectiveRoundsRaiseAccuracyAndReplayExactly)
{
    VDBPAINT_REQUIRE_DATA(kSessionScan);
    Scene scene = importRoom();
    SessionParams params;
    params.rounds = 2;
    std::vector<SessionRound> rounds;
    const std::vector<Stroke> strokes = runSimulatedSession(scene, *scene.gtLabel, params, MeanFieldParams{},
                                                            [&](const SessionRound& r, const std::vector<Stroke>&) { rounds.push_back(r); });
    ASSERT_EQ(rounds.size(), 3u);
    std::printf("corrective user on scene0001_00: overall %.3f, %.3f, %.3f after 0, 10, 20 dabs\n", rounds[0].scores.overallAccuracy,
                rounds[1].scores.overallAccuracy, rounds[2].scores.overallAccuracy);
    EXPECT_EQ(rounds[2].strokes, 20u);
    EXPECT_GT(rounds[1].scores.overallAccuracy, 0.3); // measured 0.394
    EXPECT_GE(rounds[2].scores.overallAccuracy, rounds[1].scores.overallAccuracy);

    Scene replay = importRoom();
    MeanFieldSolver solver(replay, MeanFieldParams{});
    replayStrokes(replay, solver, strokes, params.maxIterations);
    solver.writeLabels();
    ASSERT_EQ(replay.label->activeVoxelCount(), scene.label->activeVoxelCount());
    size_t differ = 0;
    openvdb::Int32Grid::ConstAccessor session = scene.label->getConstAccessor();
    for (auto it = replay.label->cbeginValueOn(); it; ++it) differ += session.getValue(it.getCoord()) != *it ? 1 : 0;
    EXPECT_EQ(differ, 0u);
}
