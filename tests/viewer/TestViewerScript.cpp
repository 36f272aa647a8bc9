// vdbpaint-viewer driven by scripted events under Xvfb: what a paint at a pixel labels, what the
// screenshots show, what --save writes.
#include "ViewerRunner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Pixels of @a image whose colour is far from grey (a class colour, not the unlabelled grey).
int colouredPixels(const cv::Mat& bgr)
{
    int n = 0;
    for (int v = 0; v < bgr.rows; ++v)
        for (int u = 0; u < bgr.cols; ++u) {
            const cv::Vec3b c = bgr.at<cv::Vec3b>(v, u);
            n += std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]}) > 60;
        }
    return n;
}

} // namespace

TEST(ViewerScript, APaintAtAPixelLabelsTheVisibleSurfaceUnderItOnly)
{
    TempDir dir;
    const CliResult r =
        runOnSlab(dir.path, "screenshot before.png\nclass 2\npaint 80 120 90 120\nwait 300\nscreenshot after.png\n", "--save painted.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("painting:"), std::string::npos) << r.out;

    const Scene painted = Scene::load(dir.path / "painted.vdb");
    ASSERT_TRUE(painted.userLabel) << r.out;
    ASSERT_GT(painted.userLabel->activeVoxelCount(), 0u);
    for (auto it = painted.userLabel->cbeginValueOn(); it; ++it) {
        EXPECT_EQ(*it, 2);
        EXPECT_LT(it.getCoord().z(), 2) << "the far face of the slab was painted at " << it.getCoord();
        // Pixels 80-90 of 320 at a 45 degree vertical field of view, 0.5 m away: x = -0.13 m.
        EXPECT_NEAR(it.getCoord().x() * kSlabVoxel, -0.13, 0.065);
    }
    const cv::Mat before = cv::imread((dir.path / "before.png").string()), after = cv::imread((dir.path / "after.png").string());
    ASSERT_FALSE(before.empty());
    ASSERT_FALSE(after.empty());
    // Under the brush the red half turns towards the class's blue (BGR images).
    EXPECT_GT(int(after.at<cv::Vec3b>(120, 85)[0]) - int(before.at<cv::Vec3b>(120, 85)[0]), 60);
}

TEST(ViewerScript, UndoAndRedoKeysAndAMissingSceneAreHandled)
{
    TempDir dir;
    ASSERT_EQ(runOnSlab(dir.path, "class 1\npaint 200 120\nkey ctrl+z\nwait 100\n", "--save undone.vdb").rc, 0);
    const Scene undone = Scene::load(dir.path / "undone.vdb");
    EXPECT_TRUE(!undone.userLabel || undone.userLabel->activeVoxelCount() == 0);

    const CliResult missing = runViewer(dir.path, "nothing-here.vdb --events events.txt");
    EXPECT_EQ(missing.rc, 1);
    EXPECT_NE(missing.out.find("nothing-here.vdb"), std::string::npos) << missing.out;
}

TEST(ViewerScript, ANewClassIsAddedByNameAndPainted)
{
    TempDir dir;
    const CliResult r = runOnSlab(dir.path, "key ctrl+n\ntype chair\nkey Return\npaint 200 120\nwait 100\n", "--save added.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    const Scene added = Scene::load(dir.path / "added.vdb");
    const ClassInfo* chair = added.classes.find("chair");
    ASSERT_NE(chair, nullptr) << added.classes.toText();
    EXPECT_EQ(chair->id, 3);
    ASSERT_TRUE(added.userLabel);
    for (auto it = added.userLabel->cbeginValueOn(); it; ++it) EXPECT_EQ(*it, 3);
}

TEST(ViewerScript, QuittingWithUnsavedStrokesAsksFirst)
{
    TempDir dir;
    for (const std::string answer : {"n", "y"}) {
        ASSERT_EQ(runOnSlab(dir.path, "class 1\npaint 200 120\nkey q\nkey " + answer + "\nclass 2\n").rc, 0);
        const Scene after = Scene::load(dir.path / "slab.vdb");
        const size_t labelled = after.userLabel ? after.userLabel->activeVoxelCount() : 0;
        if (answer == "n") EXPECT_EQ(labelled, 0u) << "n quits without saving";
        else EXPECT_GT(labelled, 0u) << "y saves to the volume, then quits";
    }
}

TEST(ViewerScript, UnsavedStrokesAreAutosavedBesideTheVolume)
{
    TempDir dir;
    ASSERT_EQ(runOnSlab(dir.path, "class 1\npaint 200 120\nwait 600\n", "--autosave-minutes 0.005").rc, 0);
    ASSERT_TRUE(std::filesystem::exists(dir.path / "slab.autosave.vdb"));
    const Scene autosaved = Scene::load(dir.path / "slab.autosave.vdb");
    ASSERT_TRUE(autosaved.userLabel);
    EXPECT_GT(autosaved.userLabel->activeVoxelCount(), 0u);
    const Scene original = Scene::load(dir.path / "slab.vdb");
    EXPECT_FALSE(original.userLabel && original.userLabel->activeVoxelCount() > 0) << "an autosave leaves the volume as it was";
    // The next session says that there is something to recover.
    writeText(dir.path / "none.txt", "wait 10\n");
    const CliResult next = runViewer(dir.path, "slab.vdb --size 320x240 --events none.txt");
    EXPECT_NE(next.out.find("recover"), std::string::npos) << next.out;
}

TEST(ViewerScript, ALassoEnclosesWhatItSurrounds)
{
    TempDir dir;
    // A lasso of class 1 around most of the red half (x < 0, the left of the image), then
    // mean-field. (Where a lone class spreads beyond it depends on how long mean-field runs.)
    // The wait leaves mean-field time to settle, with room for slow (sanitizer) builds.
    const CliResult r = runOnSlab(dir.path, "class 1\nlasso 20 20 140 20 140 220 20 220\nwait 3000\n", "--save enclosed.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("enclosed"), std::string::npos) << r.out;
    const Scene enclosed = Scene::load(dir.path / "enclosed.vdb");
    ASSERT_TRUE(enclosed.label);
    EXPECT_EQ(enclosed.label->tree().getValue(openvdb::Coord(-20, 0, 0)), 1);
    EXPECT_EQ(enclosed.label->tree().getValue(openvdb::Coord(-35, 30, 0)), 1);
    // An enclose sets unaries (eq. 7-8), not user labels.
    EXPECT_TRUE(!enclosed.userLabel || enclosed.userLabel->activeVoxelCount() == 0);
}

TEST(ViewerScript, ReplaysASequenceFusingAsItPlaysAndPaintsOnIt)
{
    TempDir dir;
    ASSERT_EQ(runCli(dir.path, "sample -o seq --frames 12").rc, 0);
    writeText(dir.path / "events.txt", "key n\nkey n\nkey space\nwait 400\nkey space\nscreenshot playing.png\nclass 1\n"
                                       "paint 150 120 170 120\nwait 200\n");
    const CliResult r = runViewer(dir.path, "--sequence seq --voxel 0.02 --size 320x240 --events events.txt --save fused.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    const Scene fused = Scene::load(dir.path / "fused.vdb");
    EXPECT_GT(fused.activeVoxelCount(), 10000u);
    ASSERT_TRUE(fused.userLabel) << r.out;
    EXPECT_GT(fused.userLabel->activeVoxelCount(), 0u);
    EXPECT_FALSE(cv::imread((dir.path / "playing.png").string()).empty());
    // The frames played are timed (fusing, the splatted view and the inset, each).
    const size_t at = r.out.find("sequence: ");
    ASSERT_NE(at, std::string::npos) << r.out;
    EXPECT_GE(std::stoi(r.out.substr(at + 10)), 2) << r.out.substr(at);
    EXPECT_NE(r.out.find("frames played, median", at), std::string::npos) << r.out.substr(at);
}

TEST(ViewerScript, ABadEventLineIsAnErrorBeforeAnyWindowOpens)
{
    TempDir dir;
    slabScene().save(dir.path / "slab.vdb");
    writeText(dir.path / "events.txt", "class 1\npaint 10\n");
    const CliResult r = runViewer(dir.path, "slab.vdb --events events.txt");
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.out.find("events.txt:2"), std::string::npos) << r.out;
}

TEST(ViewerScript, AGarbageVolumeOrALongWaitIsAnErrorBeforeAnyWindowOpens)
{
    TempDir dir;
    Scene slab = slabScene();
    slab.sdf->tree().setValueOn(slab.sdf->tree().cbeginLeaf()->origin(), std::nanf(""));
    slab.save(dir.path / "nan.vdb");
    writeText(dir.path / "events.txt", "wait 10\n");
    const CliResult nan = runViewer(dir.path, "nan.vdb --events events.txt");
    EXPECT_EQ(nan.rc, 1);
    EXPECT_NE(nan.out.find("nan.vdb: grid 'sdf'"), std::string::npos) << nan.out;
    slabScene().save(dir.path / "slab.vdb");
    writeText(dir.path / "events.txt", "wait 99999999999\n");
    const CliResult wait = runViewer(dir.path, "slab.vdb --events events.txt");
    EXPECT_EQ(wait.rc, 1);
    EXPECT_NE(wait.out.find("events.txt:1: 'wait' must be 0 to"), std::string::npos) << wait.out;
    const CliResult save = runViewer(dir.path, "slab.vdb --events events.txt --save events.txt");
    EXPECT_EQ(save.rc, 1);
    EXPECT_NE(save.out.find("events.txt: the output must be a .vdb file"), std::string::npos) << save.out;
}

TEST(ViewerScript, TwoDragsOnScanNetShowLabelColoursAndSaveTheUserLabels)
{
    VDBPAINT_REQUIRE_DATA("scannet-scene0000/scene0000_00.labels.ply");
    TempDir dir;
    const std::filesystem::path ply = sharedData() / "scannet-scene0000" / "scene0000_00.labels.ply";
    const CliResult imported = runCli(dir.path, "import " + quote(ply) + " -o s00.vdb --classes " +
                                                    quote(sharedData() / "scannet-scene0000" / "nyu40-classes.txt"));
    ASSERT_EQ(imported.rc, 0) << imported.all();
    // The default camera frames the room from above; the floor and a bed are near the centre.
    writeText(dir.path / "events.txt", "key c\nkey c\nscreenshot before.png\nclass 2\npaint 300 600 330 600 360 600 390 600\n"
                                       "class 4\npaint 470 560 490 560 510 560\nwait 1000\nscreenshot after.png\n");
    const CliResult r = runViewer(dir.path, "s00.vdb --events events.txt --save painted.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    std::printf("%s", r.out.c_str());
    const cv::Mat before = cv::imread((dir.path / "before.png").string()), after = cv::imread((dir.path / "after.png").string());
    ASSERT_FALSE(after.empty());
    // Labels display: unlabelled surfaces are grey; the strokes and what spread from them are not.
    const int colouredBefore = colouredPixels(before), colouredAfter = colouredPixels(after);
    std::printf("label-coloured pixels: %d before the strokes, %d after\n", colouredBefore, colouredAfter);
    EXPECT_GT(colouredAfter, colouredBefore + 2000);
    const Scene painted = Scene::load(dir.path / "painted.vdb");
    ASSERT_TRUE(painted.userLabel);
    EXPECT_GT(painted.userLabel->activeVoxelCount(), 50u);
    std::set<int> classes;
    for (auto it = painted.userLabel->cbeginValueOn(); it; ++it) classes.insert(*it);
    EXPECT_EQ(classes, (std::set<int>{2, 4}));
}

TEST(ViewerScript, AFailedSaveExitsNonZeroAndKeepsTheStrokesBesideTheVolume)
{
    TempDir dir;
    const CliResult r = runOnSlab(dir.path, "class 1\npaint 200 120\nwait 100\n", "--save missing/painted.vdb");
    EXPECT_EQ(r.rc, 1) << r.out;
    EXPECT_NE(r.out.find("missing/painted.vdb"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir.path / "missing"));
    // The save target's folder is missing, so the strokes go beside the volume, and the message says where.
    EXPECT_NE(r.out.find("slab.autosave.vdb"), std::string::npos) << r.out;
    const Scene kept = Scene::load(dir.path / "slab.autosave.vdb");
    ASSERT_TRUE(kept.userLabel);
    EXPECT_GT(kept.userLabel->activeVoxelCount(), 0u);
    const Scene original = Scene::load(dir.path / "slab.vdb");
    EXPECT_FALSE(original.userLabel && original.userLabel->activeVoxelCount() > 0);
}

TEST(ViewerScript, AFailedSaveAtTheQuitPromptKeepsTheWindowOpen)
{
    TempDir dir;
    // y at the prompt cannot save: the viewer stays open (Escape and Ctrl+S still reach it, and
    // fail to save again); at the end the strokes are kept.
    const CliResult r = runOnSlab(dir.path, "class 1\npaint 200 120\nkey q\nkey y\nkey Escape\nkey ctrl+s\n", "--save missing/painted.vdb");
    EXPECT_EQ(r.rc, 1) << r.out;
    const size_t first = r.out.find("could not save missing/painted.vdb");
    ASSERT_NE(first, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("could not save missing/painted.vdb", first + 1), std::string::npos) << "the viewer went on after the prompt: " << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir.path / "slab.autosave.vdb")) << r.out;
}

TEST(ViewerScript, TheSuggestionKeyTurnsTheCameraToTheNextSuggestedSpot)
{
    TempDir dir;
    // From the reset camera (above the slab, 55 degrees down) g turns to a spot face-on; the
    // second press cycles through the cached suggestions without computing them again.
    const CliResult r = runOnSlab(dir.path, "key r\nscreenshot before.png\nkey g\nwait 200\nscreenshot after.png\nkey g\n");
    ASSERT_EQ(r.rc, 0) << r.out;
    const size_t first = r.out.find("suggestion 1 of ");
    ASSERT_NE(first, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("in path cost from every label", first), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("found in", first), std::string::npos) << r.out;
    const size_t second = r.out.find("suggestion ", r.out.find('\n', first));
    ASSERT_NE(second, std::string::npos) << "the second press: " << r.out;
    EXPECT_EQ(r.out.find("found in", second), std::string::npos) << "the suggestions were cached: " << r.out;

    const cv::Mat before = cv::imread((dir.path / "before.png").string()), after = cv::imread((dir.path / "after.png").string());
    ASSERT_FALSE(before.empty());
    ASSERT_FALSE(after.empty());
    EXPECT_GT(cv::norm(before, after, cv::NORM_L1) / double(before.total()), 20.0) << "the camera did not move";
    // The spot is at the centre of the view, on the surface (not the dark backdrop).
    const cv::Vec3b centre = after.at<cv::Vec3b>(120, 160);
    EXPECT_GT(std::max({centre[0], centre[1], centre[2]}), 60) << centre;
}

TEST(ViewerScript, TheSegmentsViewShowsOneColourPerSegment)
{
    TempDir dir;
    const CliResult r = runOnSlab(dir.path, "screenshot colour.png\nkey m\nwait 100\nscreenshot segments.png\nkey m\n");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("segments: "), std::string::npos) << "the segmentation was made, with a time: " << r.out;
    EXPECT_NE(r.out.find("computed in"), std::string::npos) << r.out;
    const cv::Mat colour = cv::imread((dir.path / "colour.png").string()), segments = cv::imread((dir.path / "segments.png").string());
    ASSERT_FALSE(segments.empty());
    // The red and blue halves are two segments (the colour edge between them), in two other colours.
    const cv::Vec3b left = segments.at<cv::Vec3b>(180, 60), right = segments.at<cv::Vec3b>(180, 260);
    EXPECT_GT(cv::norm(cv::Vec3i(left) - cv::Vec3i(right)), 40.0) << left << " " << right;
    EXPECT_GT(cv::norm(cv::Vec3i(left) - cv::Vec3i(colour.at<cv::Vec3b>(180, 60))) +
                  cv::norm(cv::Vec3i(right) - cv::Vec3i(colour.at<cv::Vec3b>(180, 260))),
              40.0)
        << "segment colours, not the fused colour";
}

TEST(ViewerScript, TheSnapBrushPaintsWholeSegmentsAndUndoRestoresThem)
{
    TempDir dir;
    // A small dab on the red half, with the snap brush on: the whole red segment is painted, out
    // of view too (the window sees x within +-0.28 m of the 0.8 m slab).
    const std::string dab = "key b\nclass 2\nradius 0.02\npaint 80 180\nwait 100\n";
    const CliResult r = runOnSlab(dir.path, dab + "key b\n", "--save snapped.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("snap brush on"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("snap brush off"), std::string::npos) << r.out;
    const Scene snapped = Scene::load(dir.path / "snapped.vdb");
    ASSERT_TRUE(snapped.userLabel) << r.out;
    EXPECT_GT(snapped.userLabel->activeVoxelCount(), 2000u) << "a 2 cm dab alone paints about 40 voxels";
    EXPECT_EQ(snapped.userLabel->tree().getValue(openvdb::Coord(-38, 30, 0)), 2) << "beyond the window's edge";
    for (auto it = snapped.userLabel->cbeginValueOn(); it; ++it) {
        EXPECT_EQ(*it, 2);
        EXPECT_LT(it.getCoord().x(), 0) << "the blue half is another segment";
    }

    ASSERT_EQ(runOnSlab(dir.path, dab + "key ctrl+z\nwait 100\n", "--save undone.vdb").rc, 0);
    const Scene undone = Scene::load(dir.path / "undone.vdb");
    EXPECT_TRUE(!undone.userLabel || undone.userLabel->activeVoxelCount() == 0);
}
