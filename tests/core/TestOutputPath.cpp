#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// The message of the InputError checkOutputPath throws, or "" when it accepts.
std::string refusal(const fs::path& out, const std::vector<std::string>& kinds, const std::vector<fs::path>& inputs = {})
{
    try {
        checkOutputPath(out, kinds, inputs);
        return "";
    } catch (const InputError& e) {
        return e.what();
    }
}

} // namespace

TEST(OutputPath, AcceptsANewFileOfTheRightKindInAWritableFolder)
{
    TempDir tmp;
    EXPECT_EQ(refusal(tmp.path / "scene.vdb", {".vdb"}), "");
    EXPECT_EQ(refusal(tmp.path / "SCENE.VDB", {".vdb"}), "") << "extensions are case-insensitive";
    EXPECT_EQ(refusal(tmp.path / "dabs.strokes", {}), "");
    EXPECT_EQ(refusal(tmp.path / "dabs.txt", {}, {tmp.path / "scene.vdb"}), "");
}

TEST(OutputPath, RefusesFoldersMissingFoldersAndWrongKinds)
{
    TempDir tmp;
    EXPECT_NE(refusal(tmp.path, {".vdb"}).find("is a folder"), std::string::npos);
    EXPECT_NE(refusal(tmp.path / "no" / "s.vdb", {".vdb"}).find("does not exist"), std::string::npos);
    EXPECT_NE(refusal(tmp.path / "s.png", {".vdb"}).find("s.png: the output must be a .vdb file"), std::string::npos);
    EXPECT_NE(refusal(tmp.path / "s.vdb", {}).find("text file"), std::string::npos);
    EXPECT_NE(refusal("", {".vdb"}).find("empty"), std::string::npos);
}

TEST(OutputPath, RefusesAnInputByPathOrThroughALink)
{
    TempDir tmp;
    std::ofstream(tmp.path / "in.vdb") << "x";
    fs::create_symlink(tmp.path / "in.vdb", tmp.path / "link.vdb");
    EXPECT_NE(refusal(tmp.path / "in.vdb", {".vdb"}, {tmp.path / "in.vdb"}).find("is also an input"), std::string::npos);
    EXPECT_NE(refusal(tmp.path / "." / "in.vdb", {".vdb"}, {tmp.path / "in.vdb"}).find("is also an input"), std::string::npos);
    EXPECT_NE(refusal(tmp.path / "link.vdb", {".vdb"}, {tmp.path / "in.vdb"}).find("is also an input"), std::string::npos);
    EXPECT_THROW(checkDistinctOutputs({tmp.path / "a.png", "", tmp.path / "a.png"}), InputError);
    EXPECT_NO_THROW(checkDistinctOutputs({tmp.path / "a.png", "", tmp.path / "b.png"}));
}

TEST(OutputPath, AnOutputFolderIsCreatedUnlessAFileIsInTheWay)
{
    TempDir tmp;
    prepareOutputFolder(tmp.path / "a" / "b");
    EXPECT_TRUE(fs::is_directory(tmp.path / "a" / "b"));
    prepareOutputFolder(tmp.path / "a" / "b");  // an existing folder is fine
    { std::ofstream(tmp.path / "file") << "x"; }
    for (const fs::path& dir : {tmp.path / "file", tmp.path / "file" / "below"}) {
        try {
            prepareOutputFolder(dir);
            ADD_FAILURE() << "accepted " << dir;
        } catch (const InputError& e) {
            EXPECT_EQ(std::string(e.what()).rfind(dir.string() + ": ", 0), 0u) << e.what();
        }
    }
    EXPECT_THROW(prepareOutputFolder(""), InputError);
}
