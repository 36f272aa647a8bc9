// End-to-end tests of `vdbpaint simulate-session` and its replay through `vdbpaint label`.
#include "../CliRunner.h"
#include "../TestData.h"
#include "../eval/SessionFixtures.h"

#include "vdbpaint/label/StrokeFile.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

size_t countLines(const std::string& text, const std::string& prefix)
{
    size_t n = 0;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0 ? 1 : 0;
    return n;
}

/// Whether the "label" grids of two volumes have the same active voxels with the same values.
bool sameLabelGrids(const fs::path& a, const fs::path& b)
{
    const Scene x = Scene::load(a), y = Scene::load(b);
    if (!x.label || !y.label || x.label->activeVoxelCount() != y.label->activeVoxelCount()) return false;
    openvdb::Int32Grid::ConstAccessor other = y.label->getConstAccessor();
    for (auto it = x.label->cbeginValueOn(); it; ++it)
        if (int32_t v = 0; !other.probeValue(it.getCoord(), v) || v != *it) return false;
    return true;
}

} // namespace

TEST(SimulateSessionCli, WritesTheCurveAndStrokesThatLabelReplaysExactly)
{
    TempDir tmp;
    sessionScene().save(tmp.path / "s.vdb");
    const CliResult r = runCli(tmp.path, "simulate-session s.vdb -o s.strokes --curve c.tsv --rounds 3 --per-round 2 --radius 0.03 "
                                         "--random --seed 3 --save session.vdb");
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("round 0: no strokes, overall 0.000"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("round 3: 6 strokes (2 new)"), std::string::npos) << r.out;
    EXPECT_EQ(countLines(r.out, "overall accuracy "), 3u) << r.out;
    const std::string curve = readText(tmp.path / "c.tsv");
    EXPECT_EQ(curve.substr(0, curve.find('\n')), "strokes\toverall\tclass_average\tmean_iou\tseconds");
    EXPECT_EQ(countLines(curve, ""), 5u) << curve;
    EXPECT_EQ(countLines(curve, "6\t"), 1u) << curve;
    const std::string strokes = readText(tmp.path / "s.strokes");
    EXPECT_EQ(strokes.rfind("# vdbpaint", 0), 0u) << strokes;
    EXPECT_EQ(countLines(strokes, "solve"), 3u) << strokes;
    EXPECT_EQ(countLines(strokes, "paint "), 6u) << strokes;

    const CliResult replay = runCli(tmp.path, "label s.vdb --strokes s.strokes -o replay.vdb", "replay");
    ASSERT_EQ(replay.rc, 0) << replay.err;
    EXPECT_NE(replay.out.find("3 solves (3 converged)"), std::string::npos) << replay.out;
    EXPECT_TRUE(sameLabelGrids(tmp.path / "replay.vdb", tmp.path / "session.vdb"));
    const CliResult eval = runCli(tmp.path, "eval replay.vdb --gt label --gt-file session.vdb", "eval");
    EXPECT_EQ(eval.out.rfind("label vs label: overall 1.000, class-average 1.000, mean IoU 1.000, coverage 1.000", 0), 0u) << eval.out;
}

TEST(SimulateSessionCli, InstancesClickEveryObjectAndWriteTheirClassTable)
{
    TempDir tmp;
    sessionScene().save(tmp.path / "s.vdb");
    const CliResult r = runCli(tmp.path, "simulate-session s.vdb -o s.strokes --curve c.tsv --rounds 2 --instances --save session.vdb");
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("round 1: 3 strokes (3 new)"), std::string::npos) << r.out; // one click per object
    EXPECT_NE(r.out.find("mean IoU per object after 1 click per object: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(round 1)"), std::string::npos) << r.out;
    EXPECT_EQ(countLines(r.out, "NoC@"), 3u) << r.out;
    const std::string curve = readText(tmp.path / "c.tsv");
    EXPECT_EQ(curve.substr(0, curve.find('\n')), "strokes\toverall\tclass_average\tmean_iou\tseconds\tclicks_per_object");
    const ClassTable classes = ClassTable::read(tmp.path / "s.strokes.classes");
    ASSERT_EQ(classes.size(), 4u);
    EXPECT_EQ(classes.find(3)->name, "object_12");
    for (const Stroke& s : readStrokeFile(tmp.path / "s.strokes", classes))
        if (s.kind == Stroke::Kind::Paint) {
            EXPECT_DOUBLE_EQ(s.radius, 0.005);
        }

    const CliResult replay = runCli(tmp.path, "label s.vdb --strokes s.strokes --classes s.strokes.classes -o replay.vdb", "replay");
    ASSERT_EQ(replay.rc, 0) << replay.err;
    EXPECT_TRUE(sameLabelGrids(tmp.path / "replay.vdb", tmp.path / "session.vdb"));
}

TEST(SimulateSessionCli, BadInputIsAnErrorAndWritesNothing)
{
    TempDir tmp;
    sessionScene().save(tmp.path / "s.vdb");
    sessionScene(false).save(tmp.path / "bare.vdb");
    sessionScene(true, false).save(tmp.path / "semantic.vdb");
    const std::pair<const char*, const char*> named[] = {
        {"simulate-session bare.vdb -o x.strokes --curve x.tsv", "'gt_label'"},
        {"simulate-session semantic.vdb -o x.strokes --curve x.tsv --instances", "'gt_instance'"},
        {"simulate-session missing.vdb -o x.strokes --curve x.tsv", "missing.vdb"}};
    for (const auto& [args, what] : named) {
        const CliResult r = runCli(tmp.path, args);
        EXPECT_EQ(r.rc, 1) << args << ": " << r.err;
        EXPECT_NE(r.err.find(what), std::string::npos) << args << ": " << r.err;
    }
    EXPECT_NE(runCli(tmp.path, "simulate-session bare.vdb -o x.strokes --curve x.tsv").err.find("bare.vdb"), std::string::npos);
    for (const char* args : {"--per-round 0", "--per-round -2", "--radius 0", "--radius -0.05", "--rounds 0", "--iterations 0",
                             "--guided --random", "--per-round many", "--guided --suggest-threshold 0",
                             "--guided --suggest-cap 0.1", "--guided --suggest-min-voxels -1"}) {
        const CliResult r = runCli(tmp.path, std::string("simulate-session s.vdb -o x.strokes --curve x.tsv ") + args);
        EXPECT_NE(r.rc, 0) << args;
        EXPECT_LT(r.rc, 128) << args << ": crashed";
    }
    EXPECT_NE(runCli(tmp.path, "simulate-session s.vdb --curve x.tsv").rc, 0); // no -o
    EXPECT_FALSE(fs::exists(tmp.path / "x.strokes"));
    EXPECT_FALSE(fs::exists(tmp.path / "x.tsv"));
}
