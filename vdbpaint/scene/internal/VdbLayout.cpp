#include "vdbpaint/scene/internal/VdbLayout.h"

#include "vdbpaint/core/Error.h"

#include <blosc.h>
#include <fmt/format.h>
#include <openvdb/Exceptions.h>
#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/GridDescriptor.h>
#include <zlib.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace vdbpaint::internal {

namespace {

/// Format versions (openvdb/version.h) at which the header gained its parts: the library
/// version, the grid-offset flag, a file-wide compression flag (until per-grid flags), the UUID
/// as text; the grid descriptors name an instance parent from 221 on.
constexpr uint32_t kLibraryVersion = 211, kGridOffsets = 212, kTextUuid = 218, kSelectiveCompression = 220,
                   kPerGridCompression = 222;

/// Reads little-endian fields, each checked against the file's size.
class LengthReader {
public:
    explicit LengthReader(const std::filesystem::path& file) : mFile(file), mIn(file, std::ios::binary)
    {
        mSize = std::filesystem::file_size(file);
    }
    template <typename T> T get()
    {
        T value{};
        need(sizeof(T), "field");
        mIn.read(reinterpret_cast<char*>(&value), sizeof(T));
        if (!mIn) fail("unreadable field");
        mPos += sizeof(T);
        return value;
    }
    void skip(uint64_t bytes, const char* what)
    {
        need(bytes, what);
        seek(mPos + bytes);
    }
    void seek(uint64_t pos)
    {
        if (pos > mSize) fail("offset past the end");
        mIn.seekg(std::streamoff(pos));
        mPos = pos;
    }
    /// Continues at byte @a pos (where the reader of the file stands).
    LengthReader& at(uint64_t pos)
    {
        seek(pos);
        return *this;
    }
    /// A length-prefixed string (names, type names).
    void skipString(const char* what) { skip(get<uint32_t>(), what); }
    /// A MetaMap: a count, then per entry a name, a type name and a sized value.
    void skipMetaMap()
    {
        const uint32_t count = get<uint32_t>();
        if (count > (mSize - mPos) / 12) fail("metadata count");
        for (uint32_t i = 0; i < count; ++i) {
            skipString("metadata name");
            skipString("metadata type");
            skip(get<uint32_t>(), "metadata value");
        }
    }
    uint64_t pos() const { return mPos; }
    [[noreturn]] void fail(const std::string& what) const
    {
        throw InputError(fmt::format("{}: damaged VDB file ({} at byte {} runs past the end of the file)", mFile.string(), what, mPos));
    }

private:
    void need(uint64_t bytes, const char* what) const
    {
        if (bytes > mSize - mPos) fail(what);
    }
    std::filesystem::path mFile;
    std::ifstream mIn;
    uint64_t mSize = 0, mPos = 0;
};

/// The header and the file metadata; returns the format version.
uint32_t checkHeader(LengthReader& r)
{
    r.get<uint64_t>(); // magic number, checked by the caller
    const uint32_t version = r.get<uint32_t>();
    if (version >= kLibraryVersion) r.skip(8, "library version");
    if (version >= kGridOffsets) r.skip(1, "grid offset flag");
    if (version >= kSelectiveCompression && version < kPerGridCompression) r.skip(1, "compression flag");
    r.skip(version >= kTextUuid ? 36 : 16, "UUID");
    r.skipMetaMap();
    return version;
}

/// A grid's descriptor: its names, then the offsets of the grid, its buffers and its end.
void checkDescriptor(LengthReader& r)
{
    r.skipString("grid name");
    r.skipString("grid type");
    r.skipString("instance parent name");
    r.skip(3 * sizeof(int64_t), "grid offsets");
}

/// What precedes a grid's tree: its compression flags, metadata and transform type.
void checkGridHeader(LengthReader& r)
{
    r.get<uint32_t>(); // compression flags
    r.skipMetaMap();
    r.skipString("transform type");
}

/// io::Stream's reading, grid after grid in file order, with each part's length fields checked
/// where the stream stands before OpenVDB reads the part.
class CheckedStreamArchive : public openvdb::io::Archive {
public:
    openvdb::GridPtrVecPtr read(std::istream& in, const std::filesystem::path& file, openvdb::MetaMap::Ptr* meta)
    {
        LengthReader r(file);
        const uint32_t version = checkHeader(r);
        readHeader(in);
        // The stream only points at it: it lives until the grids are read.
        auto streamMetadata = std::make_shared<openvdb::io::StreamMetadata>();
        openvdb::io::setStreamMetadataPtr(in, streamMetadata, /*transfer=*/false);
        openvdb::io::setVersion(in, libraryVersion(), fileVersion());
        openvdb::io::setDataCompression(in, compression());
        auto fileMeta = std::make_shared<openvdb::MetaMap>();
        fileMeta->readMeta(in);
        const int32_t count = readGridCount(in);
        auto grids = std::make_shared<openvdb::GridPtrVec>();
        std::vector<openvdb::io::GridDescriptor> descriptors;
        NamedGridMap byName;
        // Older formats lay a grid out differently: only their header is checked.
        const bool checkGrids = version >= kPerGridCompression;
        for (int32_t i = 0; i < count; ++i) {
            if (checkGrids) checkDescriptor(r.at(uint64_t(in.tellg())));
            openvdb::io::GridDescriptor descriptor;
            openvdb::GridBase::Ptr grid = descriptor.read(in);
            if (!grid) throw InputError(fmt::format("{}: grid {} has an unknown type", file.string(), i));
            if (checkGrids) checkGridHeader(r.at(uint64_t(in.tellg())));
            Archive::readGrid(grid, descriptor, in);
            grids->push_back(grid);
            byName[descriptor.uniqueName()] = grid;
            descriptors.push_back(descriptor);
        }
        for (const auto& descriptor : descriptors) connectInstance(descriptor, byName);
        if (meta) *meta = fileMeta;
        return grids;
    }
};

} // namespace

openvdb::GridPtrVecPtr readCheckedVdb(std::istream& in, const std::filesystem::path& file, openvdb::MetaMap::Ptr* meta)
{
    return CheckedStreamArchive().read(in, file, meta);
}

} // namespace vdbpaint::internal

namespace openvdb {
OPENVDB_USE_VERSION_NAMESPACE
namespace OPENVDB_VERSION_NAME {
namespace io {

namespace {

/// The part of reading a chunk that Blosc and zip share. A chunk is its size as a signed 64-bit
/// integer, negative for data stored uncompressed, then that many bytes; @a data (nullptr: skip the
/// chunk) holds @a numBytes. Reads or skips an uncompressed chunk, skips a compressed one when
/// @a data is null, and returns the compressed bytes otherwise (none when it has read the chunk).
std::vector<char> compressedChunk(std::istream& is, char* data, size_t numBytes, size_t maxCompressedBytes, const char* codec)
{
    Int64 stored = 0;
    is.read(reinterpret_cast<char*>(&stored), sizeof(stored));
    if (!is.good()) OPENVDB_THROW(RuntimeError, "stream failure reading the size of a " << codec << " chunk");
    if (stored <= 0) {
        const uint64_t size = uint64_t(0) - uint64_t(stored);
        if (size != numBytes)
            OPENVDB_THROW(RuntimeError, "an uncompressed " << codec << " chunk of " << size << " bytes where " << numBytes << " were expected");
        if (data) is.read(data, std::streamsize(numBytes));
        else is.seekg(std::streamoff(numBytes), std::ios_base::cur);
        return {};
    }
    if (!data) {
        is.seekg(std::streamoff(stored), std::ios_base::cur);
        return {};
    }
    if (uint64_t(stored) > maxCompressedBytes)
        OPENVDB_THROW(RuntimeError, "a " << codec << " chunk of " << stored << " bytes for " << numBytes << " bytes of data");
    std::vector<char> compressed(static_cast<size_t>(stored));
    is.read(compressed.data(), std::streamsize(stored));
    return compressed;
}

} // namespace

/// Replaces OpenVDB 10's reader of one Blosc chunk (see VdbLayout.h).
void bloscFromStream(std::istream& is, char* data, size_t numBytes)
{
    // The writer compresses into a buffer of the data's size plus Blosc's header.
    const std::vector<char> compressed = compressedChunk(is, data, numBytes, numBytes + BLOSC_MAX_OVERHEAD, "blosc");
    if (compressed.empty()) return;
    size_t decompressedSize = 0;
    if (blosc_cbuffer_validate(compressed.data(), compressed.size(), &decompressedSize) != 0 || decompressedSize != numBytes)
        OPENVDB_THROW(RuntimeError, "a damaged blosc chunk, or one of another size than the " << numBytes << " bytes expected");
    const int decompressed = blosc_decompress_ctx(compressed.data(), data, numBytes, /*numinternalthreads=*/1);
    if (decompressed < 0 || size_t(decompressed) != numBytes)
        OPENVDB_THROW(RuntimeError, "a blosc chunk that decompresses to " << decompressed << " bytes where " << numBytes << " were expected");
}

/// Replaces OpenVDB 10's reader of one zip chunk, which has the same fault (see VdbLayout.h).
void unzipFromStream(std::istream& is, char* data, size_t numBytes)
{
    // The writer stores a chunk compressed only when that is smaller than the data.
    const std::vector<char> compressed = compressedChunk(is, data, numBytes, numBytes, "zip");
    if (compressed.empty()) return;
    uLongf decompressed = uLongf(numBytes);
    const int status = uncompress(reinterpret_cast<Bytef*>(data), &decompressed,
                                  reinterpret_cast<const Bytef*>(compressed.data()), uLong(compressed.size()));
    if (status != Z_OK || decompressed != numBytes)
        OPENVDB_THROW(RuntimeError, "a damaged zip chunk, or one of another size than the " << numBytes << " bytes expected");
}

} // namespace io
} // namespace OPENVDB_VERSION_NAME
} // namespace openvdb
