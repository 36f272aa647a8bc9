// The batch manifest (bad rows keep their place with file:line errors) and the done-records
// (a scan is done only while its key and its outputs' sizes match).
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/batch/Manifest.h"
#include "vdbpaint/batch/ScanRecord.h"
#include "vdbpaint/core/Error.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

TEST(BatchManifest, RowsResolveAgainstTheManifestsFolderAndBadRowsKeepTheirPlace)
{
    TempDir tmp;
    fs::create_directories(tmp.path / "scans" / "seq");
    writeText(tmp.path / "scans" / "a.ply", "ply\n");
    writeText(tmp.path / "scans" / "v.vdb", "");
    writeText(tmp.path / "scans" / "classes.txt", "1 wall\n");
    writeText(tmp.path / "scans" / "list.tsv", "# scans\nid\tinput\tclasses\tvoxel\toutput\n"
                                                "a\ta.ply\tclasses.txt\t0.05\t-\n"
                                                "\n"
                                                "b\tmissing.ply\t\t\t\n"
                                                "a\tv.vdb\t\t\tother\n"
                                                "s\tseq\t-\t0\n"
                                                "v\tv.vdb\t\t0.02\n"
                                                "bad/id\ta.ply\n"
                                                "w\tv.vdb\t\t\ta\n");
    const Manifest m = readManifest(tmp.path / "scans" / "list.tsv");
    ASSERT_EQ(m.rows.size(), 7u);
    const ManifestRow& a = m.rows[0];
    EXPECT_TRUE(a.error.empty()) << a.error;
    EXPECT_EQ(a.line, 3u);
    EXPECT_EQ(a.input, tmp.path / "scans" / "a.ply");
    EXPECT_EQ(a.classes, tmp.path / "scans" / "classes.txt");
    EXPECT_EQ(a.output, "a");
    EXPECT_DOUBLE_EQ(a.voxel, 0.05);
    const std::string file = (tmp.path / "scans" / "list.tsv").string();
    EXPECT_EQ(m.rows[1].error, file + ":5: " + (tmp.path / "scans" / "missing.ply").string() + ": no such file or folder");
    EXPECT_EQ(m.rows[2].error, file + ":6: duplicate id 'a' (first on line 3)");
    EXPECT_NE(m.rows[3].error.find(":7: voxel '0' is not a size"), std::string::npos) << m.rows[3].error;
    EXPECT_NE(m.rows[4].error.find(":8: ") , std::string::npos);
    EXPECT_NE(m.rows[4].error.find("keeps its own voxel size"), std::string::npos) << m.rows[4].error;
    EXPECT_NE(m.rows[5].error.find(":9: id 'bad/id'"), std::string::npos) << m.rows[5].error;
    EXPECT_NE(m.rows[6].error.find(":10: output folder 'a' is also line 3's"), std::string::npos) << m.rows[6].error;
    EXPECT_EQ(m.errors().size(), 6u);
}

TEST(BatchManifest, AManifestWithoutHeaderOrRowsIsRefused)
{
    TempDir tmp;
    writeText(tmp.path / "m.tsv", "id\tpath\n");
    EXPECT_THROW(readManifest(tmp.path / "m.tsv"), InputError);
    writeText(tmp.path / "m.tsv", "id\tinput\n");
    try {
        readManifest(tmp.path / "m.tsv");
        ADD_FAILURE() << "no rows accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("no scans listed"), std::string::npos) << e.what();
    }
    EXPECT_THROW(readManifest(tmp.path / "none.tsv"), InputError);
}

TEST(BatchRecord, AScanIsDoneWhileItsKeyAndOutputsMatch)
{
    TempDir tmp;
    writeText(tmp.path / "scan.ply", "ply\n");
    writeText(tmp.path / "m.tsv", "id\tinput\nscan\tscan.ply\n");
    const Manifest m = readManifest(tmp.path / "m.tsv");
    const fs::path dir = tmp.path / "out";
    fs::create_directories(dir);
    writeText(dir / "labels.vdb", "12345");
    ScanRecord record;
    record.key = scanKey(m.rows[0], 42, "export=labels");
    record.seconds = 1.5;
    record.bandVoxels = 7;
    record.histogram = "wall=5,floor=2";
    record.accuracy = 0.75;
    record.labelChecksum = "label:00ff";
    record.outputs = {{"labels.vdb", 5}};
    writeDoneRecord(dir, record);
    ScanState state = scanState(m.rows[0], dir, record.key);
    ASSERT_EQ(state.status, ScanStatus::Done);
    EXPECT_EQ(state.record->histogram, "wall=5,floor=2");
    EXPECT_EQ(*state.record->accuracy, 0.75);
    EXPECT_NE(summaryText(m, {state}).find("scan\tdone\t1.50\t7\t0.7500\tlabel:00ff\twall=5,floor=2\t\n"), std::string::npos)
        << summaryText(m, {state});
    // Another model, or an output of another size: not done.
    EXPECT_EQ(scanState(m.rows[0], dir, scanKey(m.rows[0], 43, "export=labels")).status, ScanStatus::Pending);
    writeText(dir / "labels.vdb", "1234");
    EXPECT_EQ(scanState(m.rows[0], dir, record.key).status, ScanStatus::Pending);
    writeFailedRecord(dir, "scan.ply: truncated");
    state = scanState(m.rows[0], dir, record.key);
    EXPECT_EQ(state.status, ScanStatus::Failed);
    EXPECT_EQ(state.error, "scan.ply: truncated");
    EXPECT_FALSE(fs::exists(dir / kDoneRecordName));
}
