#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/learn/BackgroundTrainer.h"
#include "vdbpaint/learn/ForestFile.h"
#include "vdbpaint/learn/StreamingForest.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <thread>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

/// Gaussian classes: class c has its own mean vector (entries +-separation on every value), sd 1.
class Gaussians {
public:
    Gaussians(int dimension, int classes, float separation, uint64_t seed) : mDimension(dimension), mRng(seed)
    {
        std::uniform_int_distribution<int> sign(0, 1);
        mMeans.resize(size_t(classes) * size_t(dimension));
        for (float& m : mMeans) m = separation * (sign(mRng) ? 1.f : -1.f) * std::uniform_real_distribution<float>(0.3f, 1.f)(mRng);
    }
    void sample(int c, float* x)
    {
        std::normal_distribution<float> noise(0.f, 1.f);
        for (int d = 0; d < mDimension; ++d) x[d] = mMeans[size_t(c) * size_t(mDimension) + size_t(d)] + noise(mRng);
    }
    SampleBatch iid(int classes, int perClass)
    {
        SampleBatch b{mDimension, {}, {}};
        std::vector<float> x(static_cast<size_t>(mDimension));
        for (int i = 0; i < perClass; ++i) {
            for (int c = 0; c < classes; ++c) {
                sample(c, x.data());
                b.push(x.data(), uint8_t(c));
            }
        }
        return b;
    }
    SampleBatch ofClass(int c, int count)
    {
        SampleBatch b{mDimension, {}, {}};
        std::vector<float> x(static_cast<size_t>(mDimension));
        for (int i = 0; i < count; ++i) {
            sample(c, x.data());
            b.push(x.data(), uint8_t(c));
        }
        return b;
    }

private:
    int mDimension;
    std::mt19937_64 mRng;
    std::vector<float> mMeans;
};

std::vector<float> predictAll(const StreamingForest& f, const SampleBatch& b)
{
    std::vector<float> p(b.size() * size_t(f.classCount()));
    f.predict(b.features.data(), b.size(), p.data());
    return p;
}

double accuracy(const StreamingForest& f, const SampleBatch& test, int onlyClass = -1)
{
    const std::vector<float> p = predictAll(f, test);
    const size_t C = size_t(f.classCount());
    size_t right = 0, total = 0;
    for (size_t i = 0; i < test.size(); ++i) {
        if (onlyClass >= 0 && test.labels[i] != onlyClass) continue;
        const float* row = p.data() + i * C;
        right += size_t(std::max_element(row, row + C) - row) == test.labels[i] ? 1 : 0;
        ++total;
    }
    return double(right) / double(total);
}

const FeatureSchema kSchema{12, 10};

ForestParams smallParams()
{
    ForestParams p;
    p.trees = 4;
    p.reservoirSize = 128;
    p.candidateSplits = 64;
    p.minSamplesToSplit = 16;
    p.seed = 42;
    return p;
}

} // namespace

// --- reservoirs ----------------------------------------------------------------------------------

TEST(Reservoir, SlotKeepsAtMostCapacityAndCountsEverySample)
{
    internal::Rng rng(3);
    uint32_t size = 0;
    uint64_t seen = 0;
    std::vector<int> slots;
    for (int i = 0; i < 1000; ++i) {
        const uint32_t before = size;
        const int64_t slot = internal::reservoirSlot(10, size, seen, rng);
        ASSERT_LE(size, 10u);
        ASSERT_EQ(seen, uint64_t(i + 1));
        if (i < 10) {
            EXPECT_EQ(slot, int64_t(i));  // appended while not full
            EXPECT_EQ(size, before + 1);
        } else {
            EXPECT_TRUE(slot == -1 || (slot >= 0 && slot < 10));
            EXPECT_EQ(size, 10u);
        }
        if (slot >= 0) slots.push_back(int(slot));
    }
    // Kept with probability K/i: about K (1 + ln(1000/10)) = 56 writes in all.
    EXPECT_GT(slots.size(), 35u);
    EXPECT_LT(slots.size(), 85u);
}

// Algorithm R keeps each of M items with probability exactly K/M. Fails for "keep the first K",
// for "keep the last K", and for the off-by-one "k in {1..m}" with m counted before the new item
// (the first K items are then kept with probability (K-1)/(M-1), 5 % too rarely here).
TEST(Reservoir, SamplingIsUniformOverTheStream)
{
    constexpr uint32_t K = 20;
    constexpr int M = 200, trials = 4000;
    internal::Rng rng(12345);
    std::vector<int> kept(M, 0);
    std::vector<int> reservoir(K);
    for (int t = 0; t < trials; ++t) {
        uint32_t size = 0;
        uint64_t seen = 0;
        for (int i = 0; i < M; ++i) {
            const int64_t slot = internal::reservoirSlot(K, size, seen, rng);
            if (slot >= 0) reservoir[size_t(slot)] = i;
        }
        ASSERT_EQ(size, K);
        for (int i : reservoir) ++kept[size_t(i)];
    }
    const double expected = double(trials) * K / M;  // 400
    double chi2 = 0;
    for (int k : kept) chi2 += (k - expected) * (k - expected) / expected;
    // 199 degrees of freedom (variance factor 1 - K/M): mean ~179, sd ~19.
    EXPECT_LT(chi2, 199 + 4 * std::sqrt(2.0 * 199)) << "retention counts are not uniform";
    const double first = std::accumulate(kept.begin(), kept.begin() + K, 0.0) / K;
    const double rest = std::accumulate(kept.begin() + K, kept.end(), 0.0) / (M - K);
    EXPECT_NEAR(first / expected, 1.0, 0.025);
    EXPECT_NEAR(rest / expected, 1.0, 0.01);
}

// The paper's Fig. 4: K = 10, m = 20, a split into 3 + 7 entries gives m^L = 6, m^R = 14.
TEST(Reservoir, EffectiveCountsOfEquation17)
{
    EXPECT_EQ(internal::effectiveChildCount(3, 20, 10), 6u);
    EXPECT_EQ(internal::effectiveChildCount(7, 20, 10), 14u);
    EXPECT_EQ(internal::effectiveChildCount(7, 8, 10), 7u);  // max(1, m/K): a non-full reservoir
    EXPECT_EQ(internal::effectiveChildCount(3, 25, 10), 8u); // 7.5 rounds up
    EXPECT_EQ(internal::effectiveChildCount(0, 25, 10), 0u);

    internal::Rng rng(9);
    const std::vector<uint32_t> left{101, 102, 103}, right{1, 2, 3, 4, 5, 6, 7};
    std::vector<uint32_t> child;
    EXPECT_EQ(internal::childReservoir(left.data(), 3, 20, 10, rng, child), 6u);
    ASSERT_EQ(child.size(), 6u);  // min(K, m^L) draws with replacement from T^L
    for (uint32_t id : child) EXPECT_TRUE(std::count(left.begin(), left.end(), id)) << id;
    EXPECT_EQ(internal::childReservoir(right.data(), 7, 20, 10, rng, child), 14u);
    ASSERT_EQ(child.size(), 10u);  // capped at K
    for (uint32_t id : child) EXPECT_TRUE(std::count(right.begin(), right.end(), id)) << id;
    // A parent that held everything it saw hands its entries over unchanged.
    EXPECT_EQ(internal::childReservoir(right.data(), 7, 9, 10, rng, child), 7u);
    EXPECT_EQ(child, right);
}

TEST(StreamingForest, SplitDividesTheReservoirWithEffectiveCounts)
{
    ForestParams p;
    p.trees = 1;
    p.reservoirSize = 10;
    p.minSamplesToSplit = 2;
    p.maxSplitsPerUpdate = 1;
    StreamingForest forest(FeatureSchema{1, 0}, p);
    SampleBatch b{1, {}, {}};
    for (int i = 0; i < 20; ++i) {
        const float x = i % 2 ? 1.f + float(i) : -1.f - float(i);
        b.push(&x, uint8_t(i % 2));
    }
    forest.update(b);
    const auto leaves = forest.leaves(0);
    ASSERT_EQ(leaves.size(), 2u);
    EXPECT_EQ(leaves[0].seen + leaves[1].seen, 20u);
    for (const auto& l : leaves) {
        EXPECT_EQ(l.depth, 1);
        EXPECT_EQ(l.seen % 2, 0u) << "m^d = |T^d| x m/K with m/K = 2";
        EXPECT_EQ(l.reservoir.size(), std::min<size_t>(10, l.seen));
        // The data split at 0 is pure: each child holds one class.
        EXPECT_EQ(std::count_if(l.classCounts.begin(), l.classCounts.end(), [](uint32_t c) { return c > 0; }), 1);
    }
}

TEST(StreamingForest, LeafReservoirsHoldAtMostKAndCountTheirSamples)
{
    Gaussians g(kSchema.dimension, 3, 1.f, 5);
    ForestParams p = smallParams();
    p.reservoirSize = 32;
    StreamingForest forest(kSchema, p);
    size_t splits = 0;
    for (int u = 0; u < 10; ++u) {
        const size_t before = forest.leafCount();
        forest.update(g.iid(3, 50));
        splits += forest.leafCount() - before;
        for (int t = 0; t < p.trees; ++t) {
            uint64_t seen = 0;
            size_t leafSplits = 0;
            for (const auto& l : forest.leaves(t)) {
                ASSERT_LE(l.reservoir.size(), 32u);
                ASSERT_EQ(l.reservoir.size(), std::min<uint64_t>(32, l.seen));
                ASSERT_EQ(std::accumulate(l.classCounts.begin(), l.classCounts.end(), size_t(0)), l.reservoir.size());
                for (uint32_t id : l.reservoir) ASSERT_LT(id, forest.storedSamples());
                seen += l.seen;
            }
            leafSplits = forest.leaves(t).size() - 1;
            // Eq. 17 rounds each child's count: at most 1 per split away from the samples seen.
            EXPECT_LE(std::llabs(int64_t(seen) - int64_t(forest.samplesSeen())), int64_t(leafSplits));
        }
    }
    EXPECT_GT(splits, 0u);
    EXPECT_EQ(forest.samplesSeen(), 1500u);
    EXPECT_EQ(forest.updates(), 10u);
}

TEST(StreamingForest, SplitsAtMostMaxSplitsPerUpdatePerTree)
{
    Gaussians g(kSchema.dimension, 5, 1.f, 6);
    ForestParams p = smallParams();
    p.maxSplitsPerUpdate = 2;
    StreamingForest forest(kSchema, p);
    for (int u = 0; u < 5; ++u) {
        const size_t before = forest.leafCount();
        forest.update(g.iid(5, 200));
        EXPECT_LE(forest.leafCount() - before, size_t(p.trees * 2));
    }
    EXPECT_GT(forest.leafCount(), size_t(p.trees));
}

// --- learning ------------------------------------------------------------------------------------

TEST(StreamingForest, LearnsASeparableThreeClassProblem)
{
    Gaussians g(kSchema.dimension, 3, 2.5f, 7);
    StreamingForest forest(kSchema, smallParams());
    EXPECT_EQ(forest.classCount(), 0);
    for (int u = 0; u < 10; ++u) forest.update(g.iid(3, 100));
    EXPECT_EQ(forest.classCount(), 3);
    const SampleBatch test = g.iid(3, 300);
    const double acc = accuracy(forest, test);
    EXPECT_GT(acc, 0.95);
    // Probabilities are distributions.
    const std::vector<float> prob = predictAll(forest, test);
    for (size_t i = 0; i < test.size(); ++i) {
        EXPECT_NEAR(prob[3 * i] + prob[3 * i + 1] + prob[3 * i + 2], 1.f, 1e-5f);
    }
}

// NaN goes left; with -inf among the thresholds a forest can split on "value present or not".
TEST(StreamingForest, LearnsFromWhetherAValueIsNaN)
{
    std::mt19937_64 rng(8);
    std::normal_distribution<float> noise(0.f, 1.f);
    auto make = [&](int n) {
        SampleBatch b{4, {}, {}};
        for (int i = 0; i < n; ++i) {
            const uint8_t label = uint8_t(i % 2);
            float x[4] = {noise(rng), noise(rng), noise(rng), noise(rng)};
            if (label) x[1] = std::numeric_limits<float>::quiet_NaN();  // only validity tells
            b.push(x, label);
        }
        return b;
    };
    StreamingForest forest(FeatureSchema{4, 4}, smallParams());
    for (int u = 0; u < 5; ++u) forest.update(make(200));
    EXPECT_GT(accuracy(forest, make(400)), 0.95);

    SplitFunction f{SplitFunction::Difference, 0, 1, -std::numeric_limits<float>::infinity()};
    const float valid[2] = {1.f, 2.f}, invalid[2] = {1.f, std::numeric_limits<float>::quiet_NaN()};
    EXPECT_TRUE(f.goesRight(valid));
    EXPECT_FALSE(f.goesRight(invalid));
}

// The branch-free walk (internal::WalkNode) must send every input where SplitFunction does.
TEST(StreamingForest, WalksAgreeWithSplitFunctionsOnSpecialValues)
{
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<float> values{0.f, -0.f, 1.f, -1.f, 0.5f, inf, -inf, nan, 3e38f, -3e38f, 1e-45f};
    for (SplitFunction::Kind kind : {SplitFunction::Single, SplitFunction::Sum, SplitFunction::Difference}) {
        for (float threshold : {0.f, -0.f, 1.f, -inf, inf, 3e38f}) {
            internal::Tree tree;
            tree.nodes = {internal::Node{SplitFunction{kind, 1, 0, threshold}, 1}, internal::Node{{}, -1}, internal::Node{{}, -2}};
            tree.leaves.resize(2);
            tree.leaves[0].depth = tree.leaves[1].depth = 1;
            tree.rebuildWalk();
            for (float a : values) {
                for (float b : values) {
                    const float x[2] = {b, a};  // a = x[1], b = x[0]
                    ASSERT_EQ(tree.leafOf(x), tree.nodes[0].split.goesRight(x) ? 1 : 0)
                        << "kind " << int(kind) << " threshold " << threshold << " a " << a << " b " << b;
                }
            }
        }
    }
}

// Classes arrive one after another, never to return. The reservoirs keep early classes' samples
// in the leaves; a reservoir-less online forest (bench/OnlineForestBaselines) forgets them as
// new leaves start from empty statistics (BM_ForestNonIidClasses compares the two).
TEST(StreamingForest, NonIidStreamStillPredictsEarlyClasses)
{
    constexpr int classes = 5;
    Gaussians g(kSchema.dimension, classes, 1.5f, 10);
    ForestParams p = smallParams();
    p.reservoirSize = 512;
    StreamingForest forest(kSchema, p);
    for (int c = 0; c < classes; ++c) {
        for (int b = 0; b < 4; ++b) forest.update(g.ofClass(c, 100));
    }
    const SampleBatch test = g.iid(classes, 200);
    const double all = accuracy(forest, test), first = accuracy(forest, test, 0);
    RecordProperty("accuracy_all", std::to_string(all));
    RecordProperty("accuracy_first_class", std::to_string(first));
    EXPECT_GT(all, 0.85);
    EXPECT_GT(first, 0.85);
}

// --- determinism, copies, garbage collection -------------------------------------------------------

TEST(StreamingForest, SameSeedGivesIdenticalPredictionsWithOneAndTwoThreads)
{
    auto train = [](size_t threads) {
        const tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
        Gaussians g(kSchema.dimension, 4, 1.f, 11);
        StreamingForest forest(kSchema, smallParams());
        for (int u = 0; u < 8; ++u) forest.update(g.iid(4, 100));
        const SampleBatch test = g.iid(4, 500);
        return std::make_pair(forest.nodeCount(), predictAll(forest, test));
    };
    const auto one = train(1), two = train(2);
    EXPECT_EQ(one.first, two.first);
    EXPECT_GT(one.first, size_t(smallParams().trees));
    EXPECT_EQ(one.second, two.second);  // bit for bit

    // And a different seed gives a different forest (the check can fail).
    ForestParams other = smallParams();
    other.seed = 43;
    Gaussians g(kSchema.dimension, 4, 1.f, 11);
    StreamingForest forest(kSchema, other);
    for (int u = 0; u < 8; ++u) forest.update(g.iid(4, 100));
    EXPECT_NE(predictAll(forest, g.iid(4, 500)), one.second);
}

TEST(StreamingForest, CopyIsUnaffectedByLaterUpdatesOfTheOriginal)
{
    Gaussians g(kSchema.dimension, 3, 1.f, 12);
    const SampleBatch test = g.iid(3, 200);
    std::vector<SampleBatch> later;
    for (int u = 0; u < 6; ++u) later.push_back(g.iid(3, 100));
    StreamingForest forest(kSchema, smallParams());
    forest.update(g.iid(3, 30));  // the store's last chunk is partly filled: shared, then written
    const StreamingForest copy = forest;
    const std::vector<float> before = predictAll(copy, test);
    for (const SampleBatch& b : later) forest.update(b);
    EXPECT_EQ(predictAll(copy, test), before);
    EXPECT_NE(predictAll(forest, test), before);

    // Training the copy the same way gives the same forest: it did not see the original's samples.
    StreamingForest again = copy;
    for (const SampleBatch& b : later) again.update(b);
    EXPECT_EQ(predictAll(again, test), predictAll(forest, test));
}

TEST(StreamingForest, UnreferencedSamplesAreCompactedAway)
{
    Gaussians g(4, 2, 1.f, 13);
    ForestParams p = smallParams();
    p.reservoirSize = 16;
    p.maxSplitsPerUpdate = 0;  // one leaf per tree: at most trees x K samples are referenced
    StreamingForest forest(FeatureSchema{4, 4}, p);
    for (int u = 0; u < 40; ++u) forest.update(g.iid(2, 500));
    EXPECT_EQ(forest.samplesSeen(), 40000u);
    EXPECT_LT(forest.storedSamples(), 40000u / 2);
    for (int t = 0; t < p.trees; ++t) {
        const auto leaves = forest.leaves(t);
        ASSERT_EQ(leaves.size(), 1u);
        EXPECT_EQ(leaves[0].seen, 40000u);
        for (uint32_t id : leaves[0].reservoir) EXPECT_LT(id, forest.storedSamples());
    }
}

TEST(StreamingForest, RejectsBadArguments)
{
    EXPECT_THROW(StreamingForest(FeatureSchema{0, 0}), InputError);
    EXPECT_THROW(StreamingForest(FeatureSchema{4, 5}), InputError);
    ForestParams p;
    p.reservoirSize = 0;
    EXPECT_THROW(StreamingForest(kSchema, p), InputError);
    StreamingForest forest(kSchema, smallParams());
    SampleBatch wrong{5, std::vector<float>(5, 0.f), {0}};
    EXPECT_THROW(forest.update(wrong), InputError);
    SampleBatch ragged{12, std::vector<float>(13, 0.f), {0}};
    EXPECT_THROW(forest.update(ragged), InputError);
    forest.update(SampleBatch{12, {}, {}});  // empty: nothing happens
    EXPECT_EQ(forest.samplesSeen(), 0u);
}

// --- files -----------------------------------------------------------------------------------------

namespace {

StreamingForest trainedForest(Gaussians& g)
{
    StreamingForest forest(kSchema, smallParams());
    for (int u = 0; u < 6; ++u) forest.update(g.iid(3, 100));
    return forest;
}

std::string readAll(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeAll(const fs::path& file, const std::string& bytes)
{
    std::ofstream(file, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

void expectInputError(const fs::path& file, const std::string& problem)
{
    try {
        loadForest(file);
        ADD_FAILURE() << "no InputError for " << file;
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(file.string()), std::string::npos) << what;
        EXPECT_NE(what.find(problem), std::string::npos) << what;
    }
}

/// The bytes of a small trained forest saved as @a file.
std::string savedForestBytes(const fs::path& file)
{
    Gaussians g(kSchema.dimension, 3, 1.f, 15);
    saveForest(trainedForest(g), file);
    return readAll(file);
}

/// @a bytes with the int32 at @a offset set to @a value and the trailing FNV-1a checksum redone:
/// a file damaged where the checksum cannot tell.
std::string withField(std::string bytes, size_t offset, int32_t value)
{
    std::memcpy(&bytes[offset], &value, 4);
    uint64_t h = 0xcbf29ce484222325ull;
    for (size_t i = 0; i + 8 < bytes.size(); ++i) {
        h ^= uint8_t(bytes[i]);
        h *= 0x100000001b3ull;
    }
    std::memcpy(&bytes[bytes.size() - 8], &h, 8);
    return bytes;
}

} // namespace

TEST(ForestFile, RoundTripPredictsIdenticallyAndTrainsOnIdentically)
{
    TempDir tmp;
    Gaussians g(kSchema.dimension, 3, 1.f, 14);
    StreamingForest forest = trainedForest(g);
    const fs::path file = tmp.path / "forest.vdbpf";
    saveForest(forest, file);
    StreamingForest loaded = loadForest(file);
    EXPECT_EQ(loaded.nodeCount(), forest.nodeCount());
    EXPECT_EQ(loaded.classCount(), forest.classCount());
    EXPECT_EQ(loaded.samplesSeen(), forest.samplesSeen());
    EXPECT_EQ(loaded.depth(), forest.depth());
    EXPECT_EQ(loaded.params().seed, forest.params().seed);
    EXPECT_EQ(loaded.schema().pairable, forest.schema().pairable);
    const SampleBatch test = g.iid(3, 300);
    EXPECT_EQ(predictAll(loaded, test), predictAll(forest, test));
    // Reservoirs and random state came along: training continues exactly as it would have.
    for (int u = 0; u < 3; ++u) {
        const SampleBatch b = g.iid(3, 100);
        forest.update(b);
        loaded.update(b);
    }
    EXPECT_EQ(loaded.nodeCount(), forest.nodeCount());
    EXPECT_EQ(predictAll(loaded, test), predictAll(forest, test));
    // No temporary left beside it.
    EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path), fs::directory_iterator()), 1);
}

TEST(ForestFile, AFileOfSeveralMebibytesRoundTripsByteForByte)
{
    // Rows of 2 KB and over a thousand of them: the streamed writer and reader (1 MiB pieces) cut
    // rows, and the reader reads the labels ahead of the features.
    TempDir tmp;
    const FeatureSchema wide{512, 500};
    Gaussians g(wide.dimension, 3, 1.f, 15);
    StreamingForest forest(wide, smallParams());
    for (int u = 0; u < 4; ++u) forest.update(g.iid(3, 250));
    saveForest(forest, tmp.path / "a.vdbpf");
    ASSERT_GT(fs::file_size(tmp.path / "a.vdbpf"), size_t(2) << 20);
    const StreamingForest loaded = loadForest(tmp.path / "a.vdbpf");
    const SampleBatch test = g.iid(3, 100);
    EXPECT_EQ(predictAll(loaded, test), predictAll(forest, test));
    saveForest(loaded, tmp.path / "b.vdbpf");
    EXPECT_TRUE(readAll(tmp.path / "a.vdbpf") == readAll(tmp.path / "b.vdbpf"));
}

TEST(ForestFile, TheClassTableRoundTripsAndVersion3FilesLoadWithoutOne)
{
    TempDir tmp;
    Gaussians g(kSchema.dimension, 3, 1.f, 16);
    StreamingForest forest = trainedForest(g);
    const std::string table = "0 background 0 0 0\n1 wall 10 20 30\n2 chair 200 100 0\n";
    forest.setClassTableText(table);
    saveForest(forest, tmp.path / "v4.vdbpf");
    EXPECT_EQ(loadForest(tmp.path / "v4.vdbpf").classTableText(), table);

    // Version 3 lacks the class table: after the magic, version, schema (8 bytes), parameters
    // (64), class count and sample counters (20) come the prior, the layout and `grouped`.
    std::string bytes = readAll(tmp.path / "v4.vdbpf");
    const auto u32At = [&](size_t at) {
        uint32_t v;
        std::memcpy(&v, &bytes[at], 4);
        return v;
    };
    size_t at = 104;
    at += 4 + 4 * size_t(u32At(at));
    at += 4 + size_t(u32At(at)) + 4;
    ASSERT_EQ(u32At(at), table.size());
    bytes.erase(at, 4 + table.size());
    writeAll(tmp.path / "v3.vdbpf", withField(bytes, 8, 3));
    const StreamingForest v3 = loadForest(tmp.path / "v3.vdbpf");
    EXPECT_TRUE(v3.classTableText().empty());
    const SampleBatch test = g.iid(3, 200);
    EXPECT_EQ(predictAll(v3, test), predictAll(forest, test));
}

TEST(ForestFile, DamagedTruncatedOrForeignFilesThrowInputErrorNamingTheFile)
{
    TempDir tmp;
    const std::string bytes = savedForestBytes(tmp.path / "good.vdbpf");
    ASSERT_GT(bytes.size(), 1000u);

    const fs::path truncated = tmp.path / "truncated.vdbpf";
    writeAll(truncated, bytes.substr(0, bytes.size() / 2));
    expectInputError(truncated, "checksum");
    const fs::path tiny = tmp.path / "tiny.vdbpf";
    writeAll(tiny, bytes.substr(0, 10));
    expectInputError(tiny, "truncated");

    const fs::path flipped = tmp.path / "flipped.vdbpf";
    std::string damaged = bytes;
    damaged[damaged.size() / 3] ^= 0x10;
    writeAll(flipped, damaged);
    expectInputError(flipped, "checksum");

    const fs::path version = tmp.path / "version.vdbpf";
    damaged = bytes;
    damaged[8] = 99;
    writeAll(version, damaged);
    expectInputError(version, "version");

    const fs::path foreign = tmp.path / "foreign.vdbpf";
    writeAll(foreign, "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
    expectInputError(foreign, "not a vdbpaint forest");

    expectInputError(tmp.path / "missing.vdbpf", "cannot open");
}

// Found by FuzzForestFile: sizes taken from the file's parameters, not its length, allocated
// gigabytes or seconds before any check (a feature dimension of 2^29, 60000 trees, a reservoir
// of 2^24 per leaf).
TEST(ForestFile, SizesDeclaredByItsParametersAreCheckedBeforeAllocating)
{
    TempDir tmp;
    const std::string bytes = savedForestBytes(tmp.path / "good.vdbpf");
    // After the magic number (8) and the version (4): dimension, pairable, trees, maxDepth, reservoir.
    const fs::path wide = tmp.path / "wide.vdbpf";
    writeAll(wide, withField(bytes, 12, 1 << 29));
    expectInputError(wide, "feature dimension outside 1..65536");
    const fs::path many = tmp.path / "trees.vdbpf";
    writeAll(many, withField(bytes, 20, 60000));
    expectInputError(many, "tree count exceeds the file");
    const fs::path deep = tmp.path / "reservoir.vdbpf";
    writeAll(deep, withField(bytes, 28, 1 << 24));
    setMemoryBudget(uint64_t(64) << 20);
    expectInputError(deep, "reservoirs of 16777216 would need about");
    setMemoryBudget(0);
}

// --- background training ---------------------------------------------------------------------------

TEST(BackgroundTrainer, SnapshotsAreUsableWhileTrainingAndTheLastEqualsSynchronousTraining)
{
    Gaussians g(kSchema.dimension, 4, 1.f, 16);
    std::vector<SampleBatch> batches;
    for (int u = 0; u < 12; ++u) batches.push_back(g.iid(4, 150));
    const SampleBatch test = g.iid(4, 200);

    StreamingForest sync(kSchema, smallParams());
    for (const SampleBatch& b : batches) sync.update(b);

    BackgroundTrainer trainer(StreamingForest(kSchema, smallParams()), 1);
    EXPECT_EQ(trainer.snapshot()->classCount(), 0);
    for (const SampleBatch& b : batches) trainer.enqueue(b);
    EXPECT_THROW(trainer.enqueue(SampleBatch{3, {0, 0, 0}, {1}}), InputError);
    // Predict from whatever snapshot is current while the thread trains.
    size_t snapshots = 0, lastUpdates = 0;
    while (trainer.pending() > 0 || snapshots == 0) {
        const std::shared_ptr<const StreamingForest> s = trainer.snapshot();
        ASSERT_TRUE(s);
        EXPECT_GE(s->updates(), lastUpdates);  // snapshots only move forward
        lastUpdates = s->updates();
        if (s->classCount() > 0) {
            const std::vector<float> p = predictAll(*s, test);
            const size_t C = size_t(s->classCount());
            for (size_t i = 0; i < test.size(); i += 37) {
                EXPECT_NEAR(std::accumulate(p.begin() + std::ptrdiff_t(i * C), p.begin() + std::ptrdiff_t((i + 1) * C), 0.f), 1.f, 1e-5f);
            }
        }
        ++snapshots;
    }
    trainer.waitIdle();
    EXPECT_EQ(trainer.published(), batches.size());
    const std::shared_ptr<const StreamingForest> last = trainer.snapshot();
    EXPECT_EQ(last->updates(), batches.size());
    EXPECT_EQ(last->nodeCount(), sync.nodeCount());
    EXPECT_EQ(predictAll(*last, test), predictAll(sync, test));
}

TEST(BackgroundTrainer, DestructorStopsWithBatchesStillQueued)
{
    Gaussians g(kSchema.dimension, 3, 1.f, 17);
    std::shared_ptr<const StreamingForest> kept;
    {
        BackgroundTrainer trainer(StreamingForest(kSchema, smallParams()));
        for (int u = 0; u < 50; ++u) trainer.enqueue(g.iid(3, 200));
        kept = trainer.snapshot();
    }  // joins without training the rest
    ASSERT_TRUE(kept);
    EXPECT_LE(kept->updates(), 50u);
}
