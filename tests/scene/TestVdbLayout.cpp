// A damaged length field in a VDB file is refused before OpenVDB sizes a string from it: at once,
// naming the file, instead of after seconds and gigabytes. Valid files, ours and OpenVDB's own
// io::File ones, pass.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/internal/VdbLayout.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>

#include <cstring>
#include <string>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

Scene smallScene()
{
    Scene scene(0.05, 0.2);
    for (int i = 0; i < 3; ++i) scene.sdf->tree().setValue(openvdb::Coord(i, 0, 0), 0.01f * float(i));
    scene.weight->tree().setValue(openvdb::Coord(0, 0, 0), 1.0f);
    return scene;
}

/// The message of the InputError that loading @a bytes (as FILE) throws, "" if none.
std::string loadError(const fs::path& file, const std::string& bytes)
{
    writeText(file, bytes);
    try {
        Scene::load(file);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

/// @a bytes with the 32-bit length of the first string @a name set to 2^31.
std::string withHugeLength(std::string bytes, const std::string& name)
{
    std::string field(4, '\0');
    const uint32_t length = uint32_t(name.size()), huge = 1u << 31;
    std::memcpy(&field[0], &length, 4);
    const size_t at = bytes.find(field + name);
    EXPECT_NE(at, std::string::npos) << name;
    if (at != std::string::npos) std::memcpy(&bytes[at], &huge, 4);
    return bytes;
}

} // namespace

TEST(VdbLayout, OurFilesAndOpenVdbFilesPass)
{
    TempDir tmp;
    smallScene().save(tmp.path / "ours.vdb");
    EXPECT_NO_THROW(internal::checkVdbLengths(tmp.path / "ours.vdb"));
    openvdb::io::File file((tmp.path / "theirs.vdb").string());
    file.write({smallScene().sdf, smallScene().weight});
    file.close();
    EXPECT_NO_THROW(internal::checkVdbLengths(tmp.path / "theirs.vdb"));
}

TEST(VdbLayout, AHugeLengthInFileOrGridMetadataIsRefusedNamingTheFile)
{
    TempDir tmp;
    smallScene().save(tmp.path / "s.vdb");
    const std::string good = readText(tmp.path / "s.vdb");
    // "creator" is in the file's metadata; "class" in each grid's.
    for (const char* name : {"creator", "class", "vdbpaint_checksum"}) {
        SCOPED_TRACE(name);
        const std::string msg = loadError(tmp.path / "bad.vdb", withHugeLength(good, name));
        EXPECT_EQ(msg.rfind((tmp.path / "bad.vdb").string() + ": damaged VDB file (", 0), 0u) << msg;
        EXPECT_NE(msg.find("runs past the end of the file"), std::string::npos) << msg;
    }
}

// Found by FuzzSceneLoad: a damaged format version (212) changes the header's layout, and the
// file metadata read at the new offsets asked OpenVDB for a 1 GB string.
TEST(VdbLayout, AnOlderFormatVersionIsWalkedWithItsOwnHeader)
{
    TempDir tmp;
    smallScene().save(tmp.path / "s.vdb");
    std::string bytes = readText(tmp.path / "s.vdb");
    const uint32_t version = 212;
    std::memcpy(&bytes[8], &version, 4);
    const std::string msg = loadError(tmp.path / "old.vdb", bytes);
    EXPECT_EQ(msg.rfind((tmp.path / "old.vdb").string() + ": damaged VDB file (", 0), 0u) << msg;
}
