#pragma once
/// @file StreamingForest.h
/// @brief The streaming random forest of SemanticPaint (paper section 6.1), for any feature vector.
///
/// @code
/// StreamingForest forest(FeatureSchema{509, 507}, ForestParams{});
/// SampleBatch batch{509};
/// batch.push(x, label);                         // x: 509 floats, label: class id 0..255
/// forest.update(batch);                         // one "epoch": add samples, split <= 4 leaves per tree
/// std::vector<float> p(n * forest.classCount());
/// forest.predict(features, n, p.data());        // P_F(l | D), averaged over the trees
/// @endcode
///
/// Model. Every tree is a binary tree of split functions (eq. 18) kept in a flat node array.
/// Each leaf n holds a reservoir R_n = (T_n, m_n): at most K = ForestParams::reservoirSize
/// samples T_n, a uniform sample without replacement of the m_n samples that reached the leaf
/// (Vitter's Algorithm R: the i-th sample, 1-based, is appended while i <= K, else it replaces
/// the entry j drawn uniformly from {1..i} when j <= K; the paper's "k in {1..m}" with m counted
/// before the increment would keep a new sample with probability K/(i-1), slightly too often).
/// Every tree sees every sample (no bagging); the trees differ by their random split candidates
/// and reservoir draws.
///
/// Splitting (eq. 15-17). After the samples of an update are added, each tree looks at its
/// leaves with depth < maxDepth, m_n >= minSamplesToSplit, at least two classes in T_n, and at
/// least max(1, reevaluateFraction |T_n|) reservoir entries written since the leaf was last
/// evaluated (a new leaf counts all its entries as written). The most changed of them (ties: lower
/// leaf index), at most max(maxEvaluationsPerUpdate, maxSplitsPerUpdate), are evaluated in that
/// order, and the first maxSplitsPerUpdate whose best gain exceeds minGain are split. An evaluation draws
/// ceil(candidateSplits / thresholdsPerFeature) split features afresh (see SplitFunction for the
/// families), and for each, thresholdsPerFeature thresholds equal to the feature's value at
/// reservoir entries drawn at random (NaN values skipped), plus -infinity when some entry's value
/// is NaN (so "is the value valid?" is a candidate). The reservoir is binned against the sorted
/// thresholds in one pass per feature, so one evaluation costs O(|T_n| (features x (2 reads +
/// log thresholds)) + candidates x classes). The gain is eq. (15) in bits, with |R^d| / |R| =
/// |T^d| / |T| (the effective counts of eq. 17 scale both children alike) and H from the
/// normalised label histograms of T^d. Ties keep the first candidate found.
/// On a split, T_n is partitioned; child d gets m^d = floor(|T^d| max(1, m_n / K) + 0.5)
/// (eq. 17) and, when m_n > K, min(K, m^d) entries drawn uniformly with replacement from T^d:
/// the same distribution as the paper's "stream m^d draws with replacement through a fresh
/// reservoir" (a uniform K-subset of i.i.d. draws is K i.i.d. draws), in O(K). When m_n <= K the
/// reservoir held everything seen, and T^d itself becomes the child's reservoir. Children are first
/// evaluated in the next update.
///
/// Leaf distribution. P(l | leaf) = (c_l s + alpha) / (|T| s + alpha L), c_l the count of class l
/// in T, s = m / |T| the effective count per entry (eq. 17), alpha = ForestParams::leafPrior, L =
/// classCount(); uniform when |T| = 0 and alpha = 0. The forest averages its trees.
///
/// Memory. Samples live once in a forest-wide store shared by all trees: dimension x 4 + 1 bytes
/// per stored sample (2037 B for the 509 values of a VOP); reservoirs hold 4-byte ids into it
/// (each leaf reserves K ids: K x 4 bytes, plus (8 x classCount + 32) bytes per leaf and 48
/// bytes per node). A sample stays stored while some reservoir refers to it. When the store has
/// doubled since the last compaction, the referenced samples are marked; full chunks (about
/// 1 MiB each) at least half referenced are kept as they are, the referenced rows of the others
/// are packed into new chunks, so the store stays within about twice the referenced samples and
/// compaction copies no more than it frees. Referenced samples are at most min(samples seen,
/// trees x leaves x K); the trees keep different samples, so until the leaves hold more than the
/// stream, nearly every sample is referenced. K, the number of trees and of leaves set the memory.
/// The chunks are immutable once full and shared between copies of a forest (the partly filled
/// last one is cloned before a shared copy is written), so copying a forest (BackgroundTrainer's
/// snapshots) copies nodes and reservoir ids, not features.
///
/// Speed. Tree walks are branch-free (internal::WalkNode) over 32 samples at a time, level by
/// level, so their cache misses overlap, after one sequential pass over the 32 rows that the
/// hardware prefetcher streams in; this applies to predict() and to the walks of update().
///
/// Determinism. Each tree draws from its own std::mt19937_64 (seeded from seed and the tree
/// index) in a fixed order, trees are updated in parallel but independently, and every
/// prediction sums the trees in index order: results are identical for any TBB thread count
/// (for a given standard library).
///
/// Thread safety: const members may be called concurrently; update() needs exclusive access.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace vdbpaint {

/// Layout of a feature vector. Values [0, pairable) may be combined in sums and differences (VOP
/// pixels); values [pairable, dimension) are only thresholded singly (normal-up angle, height).
struct FeatureSchema {
    int dimension = 0;  ///< floats per feature vector, >= 1
    int pairable = 0;   ///< 0 <= pairable <= dimension
    /// The last @c grouped values form one family of single thresholds (the geometric context),
    /// so that many such values do not crowd the others out of the candidates; 0 <= grouped <=
    /// dimension - pairable.
    int grouped = 0;
};

/// A split function of eq. (18): the sample goes right when f(x) > threshold, with f = x[a]
/// (Single), x[a] + x[b] (Sum) or x[a] - x[b] (Difference).
///
/// NaN (an invalid VOP pixel): f is NaN when an operand is NaN (or for inf - inf), and NaN > t is
/// false, so such a sample always goes LEFT, in training and prediction alike. A threshold of
/// -infinity therefore sends exactly the valid (non-NaN, non -inf) values right.
///
/// Families: a candidate picks one of (pairable > 0 ? 1 : 0) + (dimension - pairable - grouped)
/// + (grouped > 0 ? 1 : 0) families with equal probability: the pairable block (kind uniform over
/// Single, Sum, Difference when pairable >= 2, else Single; a and b uniform and distinct in
/// [0, pairable)), one of the other values singly (paper section 6.3: VOP, surface orientation,
/// world height), or the grouped block (one of its values, uniformly, singly).
struct SplitFunction {
    enum Kind : uint8_t { Single = 0, Sum = 1, Difference = 2 };
    Kind kind = Single;
    int32_t a = 0;          ///< index into the feature vector
    int32_t b = 0;          ///< second index for Sum and Difference; 0 (unused) for Single
    float threshold = 0.f;  ///< goes right when f(x) > threshold

    /// f(x); NaN when an operand is NaN.
    float value(const float* x) const
    {
        switch (kind) {
        case Sum: return x[a] + x[b];
        case Difference: return x[a] - x[b];
        default: return x[a];
        }
    }
    bool goesRight(const float* x) const { return value(x) > threshold; }
};

/// Training parameters. Defaults follow the paper where it gives a value.
struct ForestParams {
    int trees = 8;                    ///< number of trees, >= 1
    int maxDepth = 20;                ///< leaves at this depth (root: 0) are never split, >= 0
    int reservoirSize = 1024;         ///< K: reservoir capacity per leaf, in samples, >= 1
    int candidateSplits = 256;        ///< |Theta_n|: (feature, threshold) candidates per evaluation, >= 1
    int thresholdsPerFeature = 8;     ///< thresholds tried per drawn split feature, >= 1
    int minSamplesToSplit = 64;       ///< a leaf is evaluated only once m_n reaches this, >= 1
    double minGain = 0.01;            ///< a split needs an information gain above this, in bits, >= 0
    int maxSplitsPerUpdate = 4;       ///< leaves split per tree per update() (the paper's 4), >= 0
    int maxEvaluationsPerUpdate = 16; ///< leaves evaluated per tree per update() (at least maxSplitsPerUpdate), >= 0
    double reevaluateFraction = 0.1;  ///< re-evaluate a leaf once this fraction of T_n was rewritten, [0, 1]
    double leafPrior = 0.1;           ///< alpha: pseudo-count per class in leaf distributions, >= 0
    uint64_t seed = 1;                ///< all randomness derives from this
};

/// A batch of labelled samples: size() x dimension floats, row-major, and size() class ids.
struct SampleBatch {
    int dimension = 0;
    std::vector<float> features;   ///< size() x dimension values, NaN allowed (goes left)
    std::vector<uint8_t> labels;   ///< class ids 0..255

    size_t size() const { return labels.size(); }
    /// Appends one sample of @c dimension floats.
    void push(const float* x, uint8_t label)
    {
        features.insert(features.end(), x, x + dimension);
        labels.push_back(label);
    }
};

namespace internal {

struct ForestWriter; // ForestFile.cpp
struct ForestReader; // ForestFile.cpp

using Rng = std::mt19937_64;

/// One step of Algorithm R on a reservoir of @a capacity entries holding @a size of them after
/// @a seen samples: returns the slot the new sample goes to (== old size when appended, < size
/// when it replaces that entry) or -1 when it is discarded. Updates @a size and @a seen.
int64_t reservoirSlot(uint32_t capacity, uint32_t& size, uint64_t& seen, Rng& rng);

/// Eq. (17): m^d = floor(partSize max(1, parentSeen / capacity) + 0.5).
uint64_t effectiveChildCount(uint32_t partSize, uint64_t parentSeen, uint32_t capacity);

/// The reservoir of a child holding the @a partSize parent entries @a part (see the file comment):
/// writes its entries to @a child (cleared first) and returns its count m^d.
uint64_t childReservoir(const uint32_t* part, uint32_t partSize, uint64_t parentSeen, uint32_t capacity, Rng& rng,
                        std::vector<uint32_t>& child);

/// A split feature (threshold 0) drawn from the families described at SplitFunction.
SplitFunction drawSplitFeature(const FeatureSchema& schema, Rng& rng);

/// Shannon entropy, in bits, of a histogram of @a n non-negative counts (0 for an empty one).
double entropyBits(const double* counts, int n);

/// Sample features and labels, stored in fixed-size chunks that copies share (copy-on-write).
class SampleStore {
public:
    explicit SampleStore(int dimension = 1);
    /// Appends @a n samples; returns the id of the first (ids are consecutive).
    uint32_t append(const float* features, const uint8_t* labels, size_t n);
    const float* row(uint32_t id) const
    {
        return mChunks[id >> mShift]->features.data() + size_t(id & mMask) * size_t(mDimension);
    }
    uint8_t label(uint32_t id) const { return mChunks[id >> mShift]->labels[id & mMask]; }
    size_t size() const { return mSize; }
    int dimension() const { return mDimension; }
    /// Keeps the samples with live[id] != 0, in order; newId[id] receives their new ids.
    void compact(const std::vector<uint8_t>& live, std::vector<uint32_t>& newId);
    /// Bytes of sample data held (shared chunks counted in full).
    size_t bytes() const;

private:
    struct Chunk {
        std::vector<float> features;
        std::vector<uint8_t> labels;
    };
    int mDimension;
    uint32_t mShift;  ///< log2 of the rows per chunk
    uint32_t mMask;
    size_t mSize = 0;
    std::vector<std::shared_ptr<Chunk>> mChunks;
};

struct Node {
    SplitFunction split;  ///< meaningful when child >= 0
    int32_t child = -1;   ///< >= 0: left child (right = child + 1); < 0: leaf index -(child + 1)
};

/// A node as walked: branch-free f(x) = x[a] + ((bits of x[b]) & bMask ^ bSign), which equals
/// SplitFunction::value exactly (x + 0 for Single, a + (-b) == a - b); a leaf loops to itself
/// (threshold +inf: never right, NaN included), so a walk can take a fixed number of steps.
struct WalkNode {
    int32_t a = 0, b = 0;
    uint32_t bMask = 0, bSign = 0;
    float threshold = std::numeric_limits<float>::infinity();
    int32_t next = 0;  ///< left child (right: next + 1); the node itself for a leaf
    int32_t leaf = -1; ///< leaf index, -1 for a split node

    int32_t step(const float* x) const
    {
        uint32_t bits;
        std::memcpy(&bits, x + b, 4);
        bits = (bits & bMask) ^ bSign;
        float vb;
        std::memcpy(&vb, &bits, 4);
        return next + int32_t(x[a] + vb > threshold);
    }
};

struct Leaf {
    uint64_t seen = 0;     ///< m_n
    uint32_t size = 0;     ///< |T_n|
    uint32_t changed = 0;  ///< reservoir entries written since the last evaluation
    int32_t node = 0;      ///< its node
    int32_t depth = 0;
};

struct Tree {
    std::vector<Node> nodes{Node{}};
    std::vector<Leaf> leaves{Leaf{}};
    std::vector<uint32_t> reservoir;     ///< K ids per leaf; leaf l's entries are [l K, l K + size)
    std::vector<uint32_t> classCounts;   ///< classCount per leaf: histogram of the reservoir's labels
    std::vector<float> distribution;     ///< classCount per leaf: P(l | leaf)
    int32_t height = 0;                  ///< depth of the deepest leaf
    std::vector<WalkNode> walk;          ///< nodes as walked (rebuilt from nodes by rebuildWalk)
    Rng rng;

    /// The leaf x reaches.
    int32_t leafOf(const float* x) const
    {
        const WalkNode* w = walk.data();
        int32_t i = 0;
        for (int32_t j = w[0].step(x); j != i; j = w[j].step(x)) i = j;
        return w[i].leaf;
    }
    /// Rebuilds walk from nodes and height from leaves.
    void rebuildWalk();
};

} // namespace internal

/// The streaming random forest (see the file comment for the algorithm and its costs).
class StreamingForest {
public:
    /// @throw InputError for a schema or parameter outside the documented ranges.
    explicit StreamingForest(FeatureSchema schema, ForestParams params = {});

    /// Passes every sample of @a batch down every tree (TBB-parallel over trees), adds it to its
    /// leaf's reservoir, then splits at most maxSplitsPerUpdate leaves per tree (file comment).
    /// @throw InputError when batch.dimension differs from schema().dimension or the
    /// feature count is not size() x dimension.
    void update(const SampleBatch& batch);

    /// Writes @a count x classCount() floats: row i is P_F(l | x_i) for l = 0..classCount()-1,
    /// averaged over the trees, for the @a count feature vectors at @a features (row-major,
    /// schema().dimension floats each). TBB-parallel over blocks of samples. Nothing is written
    /// while classCount() is 0.
    void predict(const float* features, size_t count, float* probabilities) const;

    int classCount() const { return mClassCount; }  ///< 1 + the largest class id seen; 0 before any
    size_t nodeCount() const;                       ///< split and leaf nodes, all trees
    size_t leafCount() const;                       ///< leaves, all trees
    int depth() const;                              ///< deepest leaf, all trees (root: 0)
    size_t samplesSeen() const { return mSamplesSeen; }  ///< samples passed to update()
    size_t updates() const { return mUpdates; }          ///< update() calls
    size_t storedSamples() const { return mStore.size(); } ///< samples in the store (some unreferenced)
    size_t memoryBytes() const;                     ///< approximate heap bytes (store, reservoirs, nodes)
    const FeatureSchema& schema() const { return mSchema; }
    const ForestParams& params() const { return mParams; }

    /// The share of each class id in the data the samples were drawn from (empty: unknown). Not
    /// used by predict(); kept with the forest (and its file) so that a caller who trained on
    /// class-balanced samples can turn P(x | l) back into P(l | x) (see ForestPrediction.h).
    const std::vector<float>& classPrior() const { return mClassPrior; }
    void setClassPrior(std::vector<float> prior) { mClassPrior = std::move(prior); }

    /// Which features the forest was trained on (e.g. vopLayout() of VoxelOrientedPatch.h), kept
    /// with the forest so that prediction computes the same ones; empty: not recorded.
    const std::string& featureLayout() const { return mFeatureLayout; }
    void setFeatureLayout(std::string layout) { mFeatureLayout = std::move(layout); }

    /// The class table of the volumes the forest was trained on (ClassTable::toText()), kept with
    /// the forest so that predict can label a scene that has none; empty: not recorded.
    const std::string& classTableText() const { return mClassTableText; }
    void setClassTableText(std::string text) { mClassTableText = std::move(text); }

    /// What a leaf holds, for tests and diagnostics.
    struct LeafInfo {
        int depth = 0;
        uint64_t seen = 0;                   ///< m_n
        std::vector<uint32_t> reservoir;     ///< sample ids of T_n (ids change when the store compacts)
        std::vector<uint32_t> classCounts;   ///< histogram of T_n's labels, classCount() entries
    };
    std::vector<LeafInfo> leaves(int tree) const;
    /// The leaf of @a tree the feature vector @a x reaches.
    int leafOf(int tree, const float* x) const { return mTrees.at(size_t(tree)).leafOf(x); }

private:
    friend struct internal::ForestWriter;
    friend struct internal::ForestReader;

    void setClassCount(int count);
    void updateTree(internal::Tree& tree, uint32_t first, size_t count) const;
    void splitLeaves(internal::Tree& tree) const;
    bool evaluateLeaf(internal::Tree& tree, int32_t leaf, SplitFunction& best, double& bestGain) const;
    void splitLeaf(internal::Tree& tree, int32_t leaf, const SplitFunction& split) const;
    void refreshDistributions(internal::Tree& tree) const;
    /// live[id] for every store id referenced by some reservoir.
    std::vector<uint8_t> liveSamples() const;
    void collectGarbage();

    FeatureSchema mSchema;
    ForestParams mParams;
    int mClassCount = 0;
    size_t mSamplesSeen = 0;
    size_t mUpdates = 0;
    size_t mStoreAfterCompaction = 0;
    internal::SampleStore mStore;
    std::vector<internal::Tree> mTrees;
    std::vector<double> mNLogN;  ///< n log2 n for n = 0..K
    std::vector<float> mClassPrior;
    std::string mFeatureLayout;
    std::string mClassTableText;
};

} // namespace vdbpaint
