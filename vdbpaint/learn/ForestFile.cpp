#include "vdbpaint/learn/ForestFile.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Checksum.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>

namespace vdbpaint {

namespace internal {
namespace {

constexpr char kMagic[8] = {'V', 'D', 'B', 'P', 'F', 'R', 'S', 'T'};
constexpr uint32_t kVersion = 4;
/// Version 2 (no feature layout) and 3 (no class table) files are still read.
constexpr uint32_t kOldestVersion = 2;
/// The largest feature vector a file may declare (the VOP features have under a hundred).
constexpr int32_t kMaxFeatureDimension = 1 << 16;
/// The longest class table text read: 256 classes of names of up to 4000 characters.
constexpr uint32_t kMaxClassTableBytes = 1 << 20;
/// The fewest bytes a tree takes in a file: state length, node count, a node, leaf count, a leaf.
constexpr size_t kMinTreeBytes = 4 + 4 + 17 + 4 + 24;

/// Buffered writing to a stream, with the running FNV-1a of everything written (the file's
/// checksum), so that a forest is saved without a copy of it in memory.
class Writer {
public:
    explicit Writer(std::ostream& out) : mOut(out) { mBuffer.reserve(kBufferBytes); }
    template <typename T>
    void put(T v)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&v, sizeof(T));
    }
    void raw(const void* p, size_t n)
    {
        mBuffer.append(static_cast<const char*>(p), n);
        if (mBuffer.size() >= kBufferBytes) flush();
    }
    /// Writes what is buffered, then the checksum of all bytes written.
    void finish()
    {
        flush();
        const uint64_t hash = mHash;
        mOut.write(reinterpret_cast<const char*>(&hash), sizeof(hash));
    }

private:
    static constexpr size_t kBufferBytes = size_t(1) << 20;
    void flush()
    {
        mHash = fnv1a64(mBuffer.data(), mBuffer.size(), mHash);
        mOut.write(mBuffer.data(), std::streamsize(mBuffer.size()));
        mBuffer.clear();
    }
    std::ostream& mOut;
    std::string mBuffer;
    uint64_t mHash = kFnv1aBasis;
};

/// Bounds-checked, buffered reading of the payload [12, end) of a stream positioned at byte 12;
/// every failure names the file. A pointer from raw() is valid until the next read.
class Reader {
public:
    Reader(std::istream& in, size_t end, const std::filesystem::path& file) : mIn(in), mEnd(end), mFile(file) {}
    template <typename T>
    T get()
    {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        std::memcpy(&v, raw(sizeof(T)), sizeof(T));
        return v;
    }
    const char* raw(size_t n)
    {
        if (n > left()) fail("truncated record");
        if (n > mBuffer.size() - mBufferPos) refill(n);
        const char* p = mBuffer.data() + mBufferPos;
        mBufferPos += n;
        mPos += n;
        return p;
    }
    size_t position() const { return mPos; }
    size_t left() const { return mEnd - mPos; }
    [[noreturn]] void fail(const std::string& what) const
    {
        throw InputError(fmt::format("{}: damaged forest file: {} (at byte {})", mFile.string(), what, mPos));
    }
    void check(bool ok, const char* what) const
    {
        if (!ok) fail(what);
    }

private:
    static constexpr size_t kChunkBytes = size_t(1) << 20;
    /// Keeps the unread bytes and reads on to hold at least @a n (n <= left()).
    void refill(size_t n)
    {
        mBuffer.erase(0, mBufferPos);
        mBufferPos = 0;
        const size_t have = mBuffer.size();
        const size_t want = std::min(std::max(n, kChunkBytes), left());
        mBuffer.resize(want);
        mIn.read(mBuffer.data() + have, std::streamsize(want - have));
        if (size_t(mIn.gcount()) != want - have) fail("read error");
    }
    std::istream& mIn;
    std::string mBuffer;
    size_t mBufferPos = 0;
    size_t mPos = 12;
    size_t mEnd;
    const std::filesystem::path& mFile;
};

} // namespace

/// The three parts of a forest file, written with access to the forest's state.
struct ForestWriter {
    static void header(const StreamingForest& forest, Writer& w)
    {
        const FeatureSchema& s = forest.mSchema;
        const ForestParams& p = forest.mParams;
        w.raw(kMagic, sizeof(kMagic));
        w.put<uint32_t>(kVersion);
        w.put<int32_t>(s.dimension);
        w.put<int32_t>(s.pairable);
        for (int v : {p.trees, p.maxDepth, p.reservoirSize, p.candidateSplits, p.thresholdsPerFeature, p.minSamplesToSplit}) {
            w.put<int32_t>(v);
        }
        w.put<double>(p.minGain);
        w.put<int32_t>(p.maxSplitsPerUpdate);
        w.put<int32_t>(p.maxEvaluationsPerUpdate);
        w.put<double>(p.reevaluateFraction);
        w.put<double>(p.leafPrior);
        w.put<uint64_t>(p.seed);
        w.put<int32_t>(forest.mClassCount);
        w.put<uint64_t>(forest.mSamplesSeen);
        w.put<uint64_t>(forest.mUpdates);
        w.put<uint32_t>(static_cast<uint32_t>(forest.mClassPrior.size()));
        for (float v : forest.mClassPrior) w.put<float>(v);
        w.put<uint32_t>(static_cast<uint32_t>(forest.mFeatureLayout.size()));
        w.raw(forest.mFeatureLayout.data(), forest.mFeatureLayout.size());
        w.put<int32_t>(s.grouped);
        w.put<uint32_t>(static_cast<uint32_t>(forest.mClassTableText.size()));
        w.raw(forest.mClassTableText.data(), forest.mClassTableText.size());
    }

    /// Only the referenced samples, renumbered in order; returns the new id of each store id.
    static std::vector<uint32_t> samples(const StreamingForest& forest, Writer& w)
    {
        const std::vector<uint8_t> live = forest.liveSamples();
        std::vector<uint32_t> newId(live.size(), 0);
        uint64_t rows = 0;
        for (size_t id = 0; id < live.size(); ++id) {
            if (live[id]) newId[id] = uint32_t(rows++);
        }
        w.put<uint64_t>(rows);
        const size_t rowBytes = size_t(forest.mSchema.dimension) * sizeof(float);
        for (size_t id = 0; id < live.size(); ++id) {
            if (live[id]) w.raw(forest.mStore.row(uint32_t(id)), rowBytes);
        }
        for (size_t id = 0; id < live.size(); ++id) {
            if (live[id]) w.put<uint8_t>(forest.mStore.label(uint32_t(id)));
        }
        return newId;
    }

    static void trees(const StreamingForest& forest, const std::vector<uint32_t>& newId, Writer& w)
    {
        const size_t K = size_t(forest.mParams.reservoirSize);
        for (const Tree& t : forest.mTrees) {
            std::ostringstream rng;
            rng << t.rng;
            const std::string state = rng.str();
            w.put<uint32_t>(uint32_t(state.size()));
            w.raw(state.data(), state.size());
            w.put<uint32_t>(uint32_t(t.nodes.size()));
            for (const Node& n : t.nodes) {
                w.put<uint8_t>(n.split.kind);
                w.put<int32_t>(n.split.a);
                w.put<int32_t>(n.split.b);
                w.put<float>(n.split.threshold);
                w.put<int32_t>(n.child);
            }
            w.put<uint32_t>(uint32_t(t.leaves.size()));
            for (size_t l = 0; l < t.leaves.size(); ++l) {
                const Leaf& L = t.leaves[l];
                w.put<uint64_t>(L.seen);
                w.put<uint32_t>(L.size);
                w.put<uint32_t>(L.changed);
                w.put<int32_t>(L.node);
                w.put<int32_t>(L.depth);
                for (uint32_t i = 0; i < L.size; ++i) w.put<uint32_t>(newId[t.reservoir[l * K + i]]);
            }
        }
    }
};

} // namespace internal

using namespace internal;

void saveForest(const StreamingForest& forest, const std::filesystem::path& file)
{
    writeFileAtomically(file, [&](std::ostream& out) {
        Writer w(out);
        ForestWriter::header(forest, w);
        const std::vector<uint32_t> newId = ForestWriter::samples(forest, w);
        ForestWriter::trees(forest, newId, w);
        w.finish();
    });
}

namespace {

/// Sizes taken from a file's parameters rather than its length (reservoirs, class tables) are
/// refused up front when they would not fit in memory.
void requireMemoryFor(const std::filesystem::path& file, double bytes, const std::string& what)
{
    try {
        requireMemory(bytes, what, "is the forest file damaged?");
    } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}", file.string(), e.what()));
    }
}

/// Opens @a file on @a in and checks its magic, version and checksum (one streamed pass); leaves
/// @a in at byte 12 and returns the payload's end (where the checksum starts).
size_t openChecked(const std::filesystem::path& file, std::ifstream& in, uint32_t& version)
{
    in.open(file, std::ios::binary | std::ios::ate);
    if (!in) throw InputError(fmt::format("{}: cannot open forest file", file.string()));
    const size_t size = size_t(in.tellg());
    char head[12] = {};
    in.seekg(0);
    in.read(head, std::streamsize(std::min<size_t>(size, sizeof(head))));
    if (size < sizeof(kMagic) || std::memcmp(head, kMagic, sizeof(kMagic)) != 0) {
        throw InputError(fmt::format("{}: not a vdbpaint forest file (no VDBPFRST magic)", file.string()));
    }
    if (size < 12 + 8) throw InputError(fmt::format("{}: forest file truncated ({} bytes)", file.string(), size));
    std::memcpy(&version, head + 8, 4);
    if (version < kOldestVersion || version > kVersion) {
        throw InputError(fmt::format("{}: unsupported forest file version {} (this build reads {} to {})", file.string(), version,
                                     kOldestVersion, kVersion));
    }
    const size_t end = size - 8;
    uint64_t stored = 0;
    in.seekg(std::streamoff(end));
    in.read(reinterpret_cast<char*>(&stored), sizeof(stored));
    if (!in || stored != fileChecksum(file, end))
        throw InputError(fmt::format("{}: forest file checksum mismatch (damaged or truncated)", file.string()));
    in.seekg(12);
    return end;
}

/// The @a rows sample labels stored at byte @a offset of @a file (read ahead of the features).
std::vector<uint8_t> readLabels(const std::filesystem::path& file, size_t offset, size_t rows)
{
    std::ifstream in(file, std::ios::binary);
    in.seekg(std::streamoff(offset));
    std::vector<uint8_t> labels(rows);
    in.read(reinterpret_cast<char*>(labels.data()), std::streamsize(rows));
    if (!in) throw InputError(fmt::format("{}: read error", file.string()));
    return labels;
}

} // namespace

namespace internal {

/// The parts of a forest file, read into the forest's state.
struct ForestReader {
    /// Schema, parameters, class count and the texts; @a classes receives the class count.
    static StreamingForest header(Reader& r, uint32_t version, const std::filesystem::path& file, int& classes)
    {
        FeatureSchema s;
        s.dimension = r.get<int32_t>();
        s.pairable = r.get<int32_t>();
        ForestParams p;
        p.trees = r.get<int32_t>();
        p.maxDepth = r.get<int32_t>();
        p.reservoirSize = r.get<int32_t>();
        p.candidateSplits = r.get<int32_t>();
        p.thresholdsPerFeature = r.get<int32_t>();
        p.minSamplesToSplit = r.get<int32_t>();
        p.minGain = r.get<double>();
        p.maxSplitsPerUpdate = r.get<int32_t>();
        p.maxEvaluationsPerUpdate = r.get<int32_t>();
        p.reevaluateFraction = r.get<double>();
        p.leafPrior = r.get<double>();
        p.seed = r.get<uint64_t>();
        r.check(s.dimension >= 1 && s.dimension <= kMaxFeatureDimension, "feature dimension outside 1..65536");
        r.check(p.trees <= (1 << 16) && p.reservoirSize <= (1 << 24), "implausible parameters");
        // Each tree takes at least its random state, a node and a leaf (over 50 bytes): a damaged
        // count would otherwise cost seconds of seeding before the file runs out.
        r.check(size_t(std::max(p.trees, 0)) <= r.left() / kMinTreeBytes, "tree count exceeds the file");
        requireMemoryFor(file, double(std::max(p.trees, 0)) * (double(p.reservoirSize) * 4 + 256) + double(p.reservoirSize) * 8,
                         fmt::format("{} trees of reservoirs of {}", p.trees, p.reservoirSize));
        std::optional<StreamingForest> made;
        try {
            made.emplace(s, p);
        } catch (const InputError& e) {
            r.fail(e.what());
        }
        StreamingForest& f = *made;
        classes = r.get<int32_t>();
        r.check(classes >= 0 && classes <= 256, "class count outside 0..256");
        f.mSamplesSeen = r.get<uint64_t>();
        f.mUpdates = r.get<uint64_t>();
        const uint32_t priors = r.get<uint32_t>();
        r.check(priors <= 256, "implausible class prior size");
        for (uint32_t i = 0; i < priors; ++i) f.mClassPrior.push_back(r.get<float>());
        if (version >= 3) {
            const uint32_t length = r.get<uint32_t>();
            r.check(length <= 4096, "implausible feature layout length");
            f.mFeatureLayout.assign(r.raw(length), length);
            const int32_t grouped = r.get<int32_t>();
            r.check(grouped >= 0 && grouped <= s.dimension - s.pairable, "grouped feature count outside [0, dimension - pairable]");
            f.mSchema.grouped = grouped;
        }
        if (version >= 4) {
            const uint32_t length = r.get<uint32_t>();
            r.check(length <= kMaxClassTableBytes, "implausible class table length");
            f.mClassTableText.assign(r.raw(length), length);
        }
        return std::move(*made);
    }

    /// The sample store, a row at a time; returns the number of samples.
    static uint64_t samples(Reader& r, StreamingForest& f, int classes, const std::filesystem::path& file)
    {
        const uint64_t rows = r.get<uint64_t>();
        const size_t rowBytes = size_t(f.mSchema.dimension) * sizeof(float);
        r.check(rows <= std::numeric_limits<uint32_t>::max() && rows <= r.left() / (rowBytes + 1), "sample count exceeds the file");
        const std::vector<uint8_t> labels = readLabels(file, r.position() + size_t(rows) * rowBytes, size_t(rows));
        for (uint8_t label : labels) r.check(label < classes, "sample label outside the class count");
        std::vector<float> x(size_t(f.mSchema.dimension));
        for (size_t i = 0; i < rows; ++i) {
            std::memcpy(x.data(), r.raw(rowBytes), rowBytes);
            f.mStore.append(x.data(), &labels[i], 1);
        }
        r.raw(size_t(rows));
        f.mStoreAfterCompaction = f.mStore.size();
        f.setClassCount(classes);
        return rows;
    }

    static void nodes(Reader& r, Tree& t)
    {
        const uint32_t nodes = r.get<uint32_t>();
        r.check(nodes >= 1 && nodes <= r.left() / 17, "node count exceeds the file");
        t.nodes.resize(nodes);
        for (Node& n : t.nodes) {
            const uint8_t kind = r.get<uint8_t>();
            r.check(kind <= SplitFunction::Difference, "unknown split kind");
            n.split.kind = SplitFunction::Kind(kind);
            n.split.a = r.get<int32_t>();
            n.split.b = r.get<int32_t>();
            n.split.threshold = r.get<float>();
            n.child = r.get<int32_t>();
        }
    }

    static void leaves(Reader& r, const StreamingForest& f, Tree& t, uint64_t rows, const std::filesystem::path& file)
    {
        const size_t K = size_t(f.mParams.reservoirSize), C = size_t(f.mClassCount), nodes = t.nodes.size();
        const uint32_t leaves = r.get<uint32_t>();
        r.check(leaves >= 1 && leaves <= nodes && leaves <= r.left() / 24, "leaf count exceeds the file");
        r.check(nodes == 2 * size_t(leaves) - 1, "node and leaf counts do not form a binary tree");
        requireMemoryFor(file, double(leaves) * (double(K) * 4 + double(C) * 8 + 64), fmt::format("a tree of {} leaves", leaves));
        t.leaves.resize(leaves);
        t.reservoir.assign(size_t(leaves) * K, 0);
        t.classCounts.assign(size_t(leaves) * C, 0);
        t.distribution.assign(size_t(leaves) * C, 0.f);
        for (size_t l = 0; l < leaves; ++l) {
            Leaf& L = t.leaves[l];
            L.seen = r.get<uint64_t>();
            L.size = r.get<uint32_t>();
            L.changed = r.get<uint32_t>();
            L.node = r.get<int32_t>();
            L.depth = r.get<int32_t>();
            r.check(L.size <= K && L.size <= L.seen && (L.size == K || L.size == L.seen), "reservoir size inconsistent with its count");
            r.check(L.node >= 0 && size_t(L.node) < nodes && t.nodes[size_t(L.node)].child == -int32_t(l) - 1,
                    "leaf and node disagree");
            r.check(L.depth >= 0 && L.depth <= f.mParams.maxDepth, "leaf depth outside 0..maxDepth");
            t.height = std::max(t.height, L.depth);
            for (uint32_t i = 0; i < L.size; ++i) {
                const uint32_t id = r.get<uint32_t>();
                r.check(id < rows, "reservoir refers to a missing sample");
                t.reservoir[l * K + i] = id;
                ++t.classCounts[l * C + f.mStore.label(id)];
            }
        }
    }

    /// Every split node's children exist and come after it; every leaf node is a leaf.
    static void checkStructure(const Reader& r, const FeatureSchema& s, const Tree& t)
    {
        const size_t nodes = t.nodes.size();
        for (size_t i = 0; i < nodes; ++i) {
            const Node& n = t.nodes[i];
            if (n.child >= 0) {
                r.check(size_t(n.child) > i && size_t(n.child) + 1 < nodes, "child index out of range");
                r.check(n.split.a >= 0 && n.split.a < s.dimension, "split feature index outside the dimension");
                r.check(n.split.kind == SplitFunction::Single ||
                            (n.split.a < s.pairable && n.split.b >= 0 && n.split.b < s.pairable),
                        "pairwise split outside the pairable values");
                r.check(!std::isnan(n.split.threshold), "NaN threshold");
            } else {
                r.check(size_t(-(int64_t(n.child) + 1)) < t.leaves.size(), "leaf index out of range");
            }
        }
    }

    static void trees(Reader& r, StreamingForest& f, uint64_t rows, const std::filesystem::path& file)
    {
        for (Tree& t : f.mTrees) {
            const uint32_t stateBytes = r.get<uint32_t>();
            r.check(stateBytes <= r.left(), "random state exceeds the file");
            std::istringstream rng(std::string(r.raw(stateBytes), stateBytes));
            rng >> t.rng;
            r.check(!rng.fail(), "unreadable random state");
            nodes(r, t);
            leaves(r, f, t, rows, file);
            checkStructure(r, f.mSchema, t);
            t.rebuildWalk();
            f.refreshDistributions(t);
        }
    }
};

} // namespace internal

StreamingForest loadForest(const std::filesystem::path& file)
{
    std::ifstream in;
    uint32_t version = 0;
    const size_t end = openChecked(file, in, version);
    Reader r(in, end, file);
    int classes = 0;
    StreamingForest forest = ForestReader::header(r, version, file, classes);
    const uint64_t rows = ForestReader::samples(r, forest, classes, file);
    ForestReader::trees(r, forest, rows, file);
    r.check(r.left() == 0, "unexpected bytes after the last tree");
    return forest;
}

} // namespace vdbpaint
