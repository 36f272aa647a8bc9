// A damaged length field in a VDB file is refused before OpenVDB sizes a string from it: at once,
// naming the file, instead of after seconds and gigabytes. Valid files, ours and OpenVDB's own
// io::File ones, pass.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/scene/internal/VdbLayout.h"

#include <gtest/gtest.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/File.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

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

/// The bytes of one Blosc chunk as OpenVDB stores it: its signed 64-bit size, then @a payload.
std::string bloscChunk(int64_t storedSize, const std::string& payload)
{
    std::string bytes(8, '\0');
    std::memcpy(&bytes[0], &storedSize, 8);
    return bytes + payload;
}

/// 512 random values in (-0.1, 0.1): one leaf's worth that Blosc cannot shrink much.
std::vector<float> randomLeafValues()
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(-0.1f, 0.1f);
    std::vector<float> values(512);
    for (float& v : values) v = value(rng);
    return values;
}

} // namespace

TEST(VdbLayout, OurFilesAndOpenVdbFilesPass)
{
    TempDir tmp;
    smallScene().save(tmp.path / "ours.vdb");
    std::ifstream ours(tmp.path / "ours.vdb", std::ios::binary);
    openvdb::MetaMap::Ptr meta;
    EXPECT_EQ(internal::readCheckedVdb(ours, tmp.path / "ours.vdb", &meta)->size(), 3u);
    ASSERT_TRUE(meta);
    EXPECT_TRUE(meta->metaValue<std::string>("vdbpaint_checksum").size() > 0);
    // OpenVDB's own writer, with a grid saved as half floats and an instance of it.
    const Scene scene = smallScene();
    openvdb::FloatGrid::Ptr half = scene.sdf->deepCopy();
    half->setSaveFloatAsHalf(true);
    openvdb::FloatGrid::Ptr instance = half->copy();
    instance->setName("instance");
    openvdb::io::File file((tmp.path / "theirs.vdb").string());
    file.write({half, scene.weight, instance});
    file.close();
    std::ifstream theirs(tmp.path / "theirs.vdb", std::ios::binary);
    const openvdb::GridPtrVecPtr grids = internal::readCheckedVdb(theirs, tmp.path / "theirs.vdb", nullptr);
    ASSERT_EQ(grids->size(), 3u);
    const auto read = openvdb::gridPtrCast<openvdb::FloatGrid>((*grids)[0]);
    EXPECT_EQ(read->tree().activeVoxelCount(), 3u);
    EXPECT_NEAR(read->tree().getValue(openvdb::Coord(2, 0, 0)), 0.02f, 1e-4f);
    EXPECT_EQ(&(*grids)[2]->baseTree(), &(*grids)[0]->baseTree()); // the instance shares the tree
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

// Found by FuzzSceneLoad: the grids were checked at the offsets their descriptors state, which
// OpenVDB's stream reading does not use; with the header's grid-offset flag cleared they were not
// checked at all, and a grid's metadata asked for a 900 MB string.
TEST(VdbLayout, GridsAreCheckedWhereTheStreamStandsWhateverTheOffsetsSay)
{
    TempDir tmp;
    smallScene().save(tmp.path / "s.vdb");
    std::string bytes = withHugeLength(readText(tmp.path / "s.vdb"), "class");
    bytes[20] = '\0'; // magic (8), format version (4), library version (8), then the flag
    const std::string msg = loadError(tmp.path / "bad.vdb", bytes);
    EXPECT_EQ(msg.rfind((tmp.path / "bad.vdb").string() + ": damaged VDB file (", 0), 0u) << msg;
    EXPECT_NE(msg.find("runs past the end of the file"), std::string::npos) << msg;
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

// OpenVDB 10's bloscFromStream and unzipFromStream read an uncompressed chunk at its stated length
// before comparing it with the buffer: a heap overflow (found by FuzzSceneLoad). VdbLayout.cpp
// replaces both.
TEST(VdbLayout, AnUncompressedChunkLongerThanItsBufferIsRefusedBeforeReading)
{
    for (auto* read : {&openvdb::io::bloscFromStream, &openvdb::io::unzipFromStream}) {
        std::istringstream in(bloscChunk(-1064, std::string(1064, 'y')));
        std::vector<char> buffer(4096, 'x'); // 64 bytes expected; the rest shows any overrun
        EXPECT_THROW(read(in, buffer.data(), 64), openvdb::RuntimeError);
        EXPECT_EQ(std::string(buffer.begin(), buffer.end()), std::string(4096, 'x'));
    }
}

TEST(VdbLayout, AHugeOrDamagedCompressedChunkIsRefusedBeforeAllocating)
{
    for (auto* read : {&openvdb::io::bloscFromStream, &openvdb::io::unzipFromStream}) {
        std::istringstream in(bloscChunk(int64_t(1) << 40, "abc"));
        std::vector<char> buffer(64);
        EXPECT_THROW(read(in, buffer.data(), 64), openvdb::RuntimeError);
        std::istringstream damaged(bloscChunk(40, std::string(40, '\x7f'))); // neither Blosc nor zlib
        EXPECT_THROW(read(damaged, buffer.data(), 64), openvdb::RuntimeError);
    }
}

TEST(VdbLayout, BloscAndZipChunksReadBackAndAreSkipped)
{
    const std::vector<float> values = randomLeafValues();
    std::ostringstream out;
    openvdb::io::bloscToStream(out, reinterpret_cast<const char*>(values.data()), sizeof(float), values.size());
    out << "end";
    std::istringstream in(out.str() + out.str());
    std::vector<float> read(values.size());
    openvdb::io::bloscFromStream(in, reinterpret_cast<char*>(read.data()), read.size() * sizeof(float));
    EXPECT_EQ(read, values);
    std::string tail(3, ' ');
    in.read(&tail[0], 3);
    EXPECT_EQ(tail, "end");
    openvdb::io::bloscFromStream(in, nullptr, read.size() * sizeof(float));
    in.read(&tail[0], 3);
    EXPECT_EQ(tail, "end");
    std::ostringstream zipped;
    openvdb::io::zipToStream(zipped, reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
    std::istringstream unzipped(zipped.str());
    std::fill(read.begin(), read.end(), 0.0f);
    openvdb::io::unzipFromStream(unzipped, reinterpret_cast<char*>(read.data()), read.size() * sizeof(float));
    EXPECT_EQ(read, values);
    // Stored uncompressed, as OpenVDB does when Blosc fails.
    std::istringstream raw(bloscChunk(-16, std::string(reinterpret_cast<const char*>(values.data()), 16)));
    openvdb::io::bloscFromStream(raw, reinterpret_cast<char*>(read.data()), 16);
    EXPECT_EQ(read[3], values[3]);
}

// The replacement is the one OpenVDB's own reader calls, in the tests and in the CLI: a leaf's
// chunk damaged in a saved scene is named, through Scene::load, as a damaged file.
TEST(VdbLayout, ADamagedLeafChunkInASceneIsADamagedFile)
{
    TempDir tmp;
    Scene scene(0.05, 0.2);
    const std::vector<float> values = randomLeafValues();
    auto* leaf = scene.sdf->tree().touchLeaf(openvdb::Coord(0));
    for (openvdb::Index i = 0; i < 512; ++i) leaf->setValueOn(i, values[i]);
    scene.save(tmp.path / "s.vdb");
    std::string bytes = readText(tmp.path / "s.vdb");
    const int64_t chunkSize =
        int64_t(openvdb::io::bloscToStreamSize(reinterpret_cast<const char*>(values.data()), sizeof(float), 512));
    std::string field(8, '\0');
    std::memcpy(&field[0], &chunkSize, 8);
    const size_t at = bytes.find(field);
    ASSERT_NE(at, std::string::npos);
    const int64_t longer = -int64_t(values.size() * sizeof(float) + 4096);
    std::memcpy(&bytes[at], &longer, 8);
    const std::string msg = loadError(tmp.path / "bad.vdb", bytes);
    EXPECT_EQ(msg.rfind((tmp.path / "bad.vdb").string() + ": damaged or unreadable VDB file (", 0), 0u) << msg;
    EXPECT_NE(msg.find("uncompressed blosc chunk of 6144 bytes where 2048 were expected"), std::string::npos) << msg;
    const CliResult info = runCli(tmp.path, "info bad.vdb");
    EXPECT_EQ(info.rc, 1) << info.all();
    EXPECT_NE(info.err.find("uncompressed blosc chunk of 6144 bytes"), std::string::npos) << info.all();
}
