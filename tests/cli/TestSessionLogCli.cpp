// `vdbpaint label --strokes` on a viewer's session log (written here by hand): its drags paint
// only what their camera saw, undo and redo are honoured, the classes it adds are in the output;
// a damaged line is an error naming file and line, and nothing is written.
#include "../CliRunner.h"
#include "../session/SessionFixtures.h"

#include "vdbpaint/label/StrokeFile.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// A timed drag line seen by the slab's test camera.
std::string drag() { return "@1.5 " + slabDragLine(); }

/// Counts the user labels of @a volume per class; -1 counts those on the slab's back face.
std::map<int, size_t> counts(const fs::path& volume)
{
    const Scene scene = Scene::load(volume);
    std::map<int, size_t> out;
    if (scene.userLabel)
        for (auto it = scene.userLabel->cbeginValueOn(); it; ++it) ++out[it.getCoord().z() >= 2 ? -1 : *it];
    return out;
}

} // namespace

TEST(SessionLogCli, LabelReplaysTheDragsUndoRedoAndClassesOfASessionLog)
{
    TempDir tmp;
    slabScene().save(tmp.path / "slab.vdb");
    // Through the slab: a plain strokes line would paint its back face too.
    const std::string through = " 0.05 -0.2 0 0.01 -0.1 0 0.01\n";
    writeText(tmp.path / "s.session", std::string(kSessionLogHeader) + "\n@0 open slab.vdb\n" + drag() + "@1.6 paint 1" + through +
                                          drag() + "@2 paint 2 0.05 0.2 0 0.01\n@2.1 undo\n@2.2 redo\n@2.3 undo\n" +
                                          "@3 class 3 lamp 1 2 3\n" + drag() + "@3.5 paint 3 0.03 0 0.2 0.01\n@4 mode train\n@5 quit\n");
    const CliResult r = runCli(tmp.path, "label slab.vdb --strokes s.session -o out.vdb");
    ASSERT_EQ(r.rc, 0) << r.all();
    const std::map<int, size_t> labels = counts(tmp.path / "out.vdb");
    EXPECT_GT(labels.count(1), 0u);
    EXPECT_EQ(labels.count(2), 0u) << "undone, redone, undone";
    EXPECT_GT(labels.count(3), 0u);
    EXPECT_EQ(labels.count(-1), 0u) << "the back face is out of the drags' view";
    EXPECT_NE(Scene::load(tmp.path / "out.vdb").classes.find("lamp"), nullptr);

    writeText(tmp.path / "plain.strokes", "paint 1" + through);
    ASSERT_EQ(runCli(tmp.path, "label slab.vdb --strokes plain.strokes -o plain.vdb").rc, 0);
    EXPECT_GT(counts(tmp.path / "plain.vdb").count(-1), 0u) << "without a drag, every surface voxel in reach";
}

TEST(SessionLogCli, ADamagedSessionLineIsAnErrorNamingFileAndLineAndNothingIsWritten)
{
    TempDir tmp;
    slabScene().save(tmp.path / "slab.vdb");
    writeText(tmp.path / "s.session", std::string(kSessionLogHeader) + "\n" + drag() + "@1.6 paint 1 0.05 0 0 0\n@2 undo\n@2.1 redo x\n");
    const CliResult bad = runCli(tmp.path, "label slab.vdb --strokes s.session -o out.vdb");
    EXPECT_EQ(bad.rc, 1);
    EXPECT_NE(bad.err.find("s.session:5: redo takes no arguments"), std::string::npos) << bad.all();
    writeText(tmp.path / "s.session", std::string(kSessionLogHeader) + "\n@2 undo\n");
    const CliResult nothing = runCli(tmp.path, "label slab.vdb --strokes s.session -o out.vdb");
    EXPECT_EQ(nothing.rc, 1);
    EXPECT_NE(nothing.err.find("s.session:2: undo with nothing to undo"), std::string::npos) << nothing.all();
    EXPECT_FALSE(fs::exists(tmp.path / "out.vdb"));
}
