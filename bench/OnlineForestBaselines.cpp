#include "OnlineForestBaselines.h"

#include "vdbpaint/core/Error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vdbpaint::bench {
namespace internal {

using vdbpaint::internal::Rng;

enum class Rule { Saffari, Hoeffding };

struct Settings {
    Rule rule = Rule::Saffari;
    int trees = 8, maxDepth = 20, candidateSplits = 256, thresholdsPerFeature = 8;
    int minSamples = 64, checkEvery = 10;
    double minGain = 0.01;
    bool bagging = false;
    int gracePeriod = 200;
    double delta = 1e-6, tieThreshold = 0.05;
    uint64_t seed = 1;
};

/// Information gain (bits) of a left/right split of class histograms.
double gainOf(const float* left, const float* right, size_t C)
{
    double nl = 0, nr = 0, sl = 0, sr = 0, sp = 0;
    for (size_t c = 0; c < C; ++c) {
        const double l = left[c], r = right[c], p = l + r;
        nl += l;
        nr += r;
        if (l > 0) sl += l * std::log2(l);
        if (r > 0) sr += r * std::log2(r);
        if (p > 0) sp += p * std::log2(p);
    }
    const double n = nl + nr;
    if (nl <= 0 || nr <= 0) return 0.0;
    const double hp = std::log2(n) - sp / n;
    const double hl = std::log2(nl) - sl / nl;
    const double hr = std::log2(nr) - sr / nr;
    return hp - (nl * hl + nr * hr) / n;
}

struct CLeaf {
    std::vector<SplitFunction> candidates;
    std::vector<int32_t> armAt;  ///< arrival index that sets the threshold; -1 once set
    std::vector<float> stats;    ///< candidate x {left, right} x classes
    std::vector<float> counts;   ///< classes: the leaf's label histogram
    size_t classes = 0;
    double weight = 0.0;         ///< samples counted (Poisson-weighted for ORF)
    uint64_t arrivals = 0;
    uint64_t lastCheck = 0;
    int depth = 0;
    int32_t node = 0;
};

struct CNode {
    SplitFunction split;
    int32_t child = -1;  ///< as StreamingForest: >= 0 left child, < 0 leaf -(child + 1)
};

struct CTree {
    std::vector<CNode> nodes{CNode{}};
    std::vector<CLeaf> leaves;
    Rng rng;

    int32_t leafOf(const float* x) const
    {
        int32_t i = 0;
        while (nodes[size_t(i)].child >= 0) i = nodes[size_t(i)].child + (nodes[size_t(i)].split.goesRight(x) ? 1 : 0);
        return -(nodes[size_t(i)].child + 1);
    }
};

class CandidateStatsForest {
public:
    CandidateStatsForest(FeatureSchema schema, Settings s) : mSchema(schema), mS(s)
    {
        if (schema.dimension < 1 || schema.pairable < 0 || schema.pairable > schema.dimension || s.trees < 1 ||
            s.candidateSplits < 1 || s.thresholdsPerFeature < 1) {
            throw InputError("online forest baseline: bad schema or parameters");
        }
        mTrees.resize(size_t(s.trees));
        for (size_t t = 0; t < mTrees.size(); ++t) {
            std::seed_seq seq{uint32_t(s.seed), uint32_t(s.seed >> 32), uint32_t(t), 0x0bfu};
            mTrees[t].rng.seed(seq);
            mTrees[t].leaves.push_back(newLeaf(mTrees[t], 0, 0));
        }
    }

    void update(const SampleBatch& batch)
    {
        if (batch.dimension != mSchema.dimension || batch.features.size() != batch.size() * size_t(mSchema.dimension)) {
            throw InputError("online forest baseline: batch does not fit the schema");
        }
        if (batch.size() == 0) return;
        mClasses = std::max(mClasses, size_t(*std::max_element(batch.labels.begin(), batch.labels.end())) + 1);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, mTrees.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t t = r.begin(); t != r.end(); ++t) {
                for (size_t i = 0; i < batch.size(); ++i) {
                    add(mTrees[t], batch.features.data() + i * size_t(mSchema.dimension), batch.labels[i]);
                }
            }
        });
    }

    void predict(const float* features, size_t count, float* probabilities) const
    {
        const size_t C = mClasses;
        if (C == 0 || count == 0) return;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 256), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const float* x = features + i * size_t(mSchema.dimension);
                float* out = probabilities + i * C;
                std::fill(out, out + C, 0.f);
                for (const CTree& t : mTrees) {
                    const CLeaf& L = t.leaves[size_t(t.leafOf(x))];
                    double total = 0;
                    for (size_t c = 0; c < L.classes; ++c) total += L.counts[c];
                    for (size_t c = 0; c < C; ++c) {
                        const double v = c < L.classes ? L.counts[c] : 0.0;
                        out[c] += float(total > 0 ? v / total : 1.0 / double(C));
                    }
                }
                for (size_t c = 0; c < C; ++c) out[c] /= float(mTrees.size());
            }
        });
    }

    int classCount() const { return int(mClasses); }
    size_t nodeCount() const
    {
        size_t n = 0;
        for (const CTree& t : mTrees) n += t.nodes.size();
        return n;
    }

private:
    CLeaf newLeaf(CTree& tree, int depth, int32_t node) const
    {
        CLeaf L;
        L.depth = depth;
        L.node = node;
        const int T = mS.thresholdsPerFeature;
        const int features = (mS.candidateSplits + T - 1) / T;
        for (int f = 0; f < features; ++f) {
            const SplitFunction sf = vdbpaint::internal::drawSplitFeature(mSchema, tree.rng);
            for (int j = 0; j < T; ++j) {
                L.candidates.push_back(sf);
                L.armAt.push_back(j);
            }
        }
        return L;
    }

    static void ensureClasses(CLeaf& L, size_t C)
    {
        if (L.classes >= C) return;
        std::vector<float> stats(L.candidates.size() * 2 * C, 0.f);
        for (size_t k = 0; k < L.candidates.size() * 2; ++k) {
            std::copy_n(L.stats.begin() + std::ptrdiff_t(k * L.classes), L.classes, stats.begin() + std::ptrdiff_t(k * C));
        }
        L.stats = std::move(stats);
        L.counts.resize(C, 0.f);
        L.classes = C;
    }

    void add(CTree& tree, const float* x, uint8_t label) const
    {
        float w = 1.f;
        if (mS.bagging) {
            const int k = std::poisson_distribution<int>(1.0)(tree.rng);
            if (k == 0) return;
            w = float(k);
        }
        const int32_t leaf = tree.leafOf(x);
        CLeaf& L = tree.leaves[size_t(leaf)];
        ensureClasses(L, mClasses);
        const size_t C = L.classes;
        const uint64_t a = L.arrivals++;
        const size_t T = size_t(mS.thresholdsPerFeature);
        for (size_t f = 0; f * T < L.candidates.size(); ++f) {
            const float v = L.candidates[f * T].value(x);
            for (size_t i = f * T; i < std::min(L.candidates.size(), (f + 1) * T); ++i) {
                if (L.armAt[i] >= 0) {
                    if (uint64_t(L.armAt[i]) != a) continue;
                    if (std::isnan(v)) {
                        ++L.armAt[i];
                        continue;
                    }
                    L.candidates[i].threshold = v;
                    L.armAt[i] = -1;
                }
                const size_t side = v > L.candidates[i].threshold ? 1 : 0;
                L.stats[(i * 2 + side) * C + label] += w;
            }
        }
        L.counts[label] += w;
        L.weight += double(w);
        if (L.depth >= mS.maxDepth) return;
        if (mS.rule == Rule::Saffari) {
            if (L.weight < mS.minSamples || L.arrivals - L.lastCheck < uint64_t(mS.checkEvery)) return;
            L.lastCheck = L.arrivals;
            double best = -1;
            size_t bestI = 0;
            for (size_t i = 0; i < L.candidates.size(); ++i) {
                if (L.armAt[i] >= 0) continue;
                const double g = gainOf(&L.stats[i * 2 * C], &L.stats[(i * 2 + 1) * C], C);
                if (g > best) {
                    best = g;
                    bestI = i;
                }
            }
            if (best > mS.minGain) split(tree, leaf, bestI);
        } else {
            if (L.arrivals - L.lastCheck < uint64_t(mS.gracePeriod)) return;
            L.lastCheck = L.arrivals;
            double g1 = -1, g2 = -1;
            size_t bestI = 0;
            for (size_t f = 0; f * T < L.candidates.size(); ++f) {
                double gf = -1;
                size_t gi = 0;
                for (size_t i = f * T; i < std::min(L.candidates.size(), (f + 1) * T); ++i) {
                    if (L.armAt[i] >= 0) continue;
                    const double g = gainOf(&L.stats[i * 2 * C], &L.stats[(i * 2 + 1) * C], C);
                    if (g > gf) {
                        gf = g;
                        gi = i;
                    }
                }
                if (gf > g1) {
                    g2 = g1;
                    g1 = gf;
                    bestI = gi;
                } else if (gf > g2) {
                    g2 = gf;
                }
            }
            const double R = std::log2(double(std::max<size_t>(2, C)));
            const double eps = std::sqrt(R * R * std::log(1.0 / mS.delta) / (2.0 * L.weight));
            if (g1 > 0 && (g1 - std::max(0.0, g2) > eps || eps < mS.tieThreshold)) split(tree, leaf, bestI);
        }
    }

    void split(CTree& tree, int32_t leaf, size_t candidate) const
    {
        const CLeaf& P = tree.leaves[size_t(leaf)];
        const size_t C = P.classes;
        const SplitFunction sf = P.candidates[candidate];
        std::vector<float> leftCounts(P.stats.begin() + std::ptrdiff_t(candidate * 2 * C),
                                      P.stats.begin() + std::ptrdiff_t((candidate * 2 + 1) * C));
        std::vector<float> rightCounts(P.stats.begin() + std::ptrdiff_t((candidate * 2 + 1) * C),
                                       P.stats.begin() + std::ptrdiff_t((candidate * 2 + 2) * C));
        const int depth = P.depth;
        const int32_t node = P.node;
        const int32_t child = int32_t(tree.nodes.size());
        const int32_t rightLeaf = int32_t(tree.leaves.size());
        tree.nodes[size_t(node)].split = sf;
        tree.nodes[size_t(node)].child = child;
        tree.nodes.push_back(CNode{SplitFunction{}, -(leaf + 1)});
        tree.nodes.push_back(CNode{SplitFunction{}, -(rightLeaf + 1)});
        auto make = [&](int32_t n, std::vector<float> counts) {
            CLeaf L = newLeaf(tree, depth + 1, n);
            L.classes = C;
            L.stats.assign(L.candidates.size() * 2 * C, 0.f);
            L.counts = std::move(counts);
            return L;
        };
        CLeaf left = make(child, std::move(leftCounts));
        CLeaf right = make(child + 1, std::move(rightCounts));
        tree.leaves[size_t(leaf)] = std::move(left);  // P is dangling from here
        tree.leaves.push_back(std::move(right));
    }

    FeatureSchema mSchema;
    Settings mS;
    size_t mClasses = 0;
    std::vector<CTree> mTrees;
};

} // namespace internal

namespace {
internal::Settings orfSettings(const OnlineForestParams& p)
{
    internal::Settings s;
    s.rule = internal::Rule::Saffari;
    s.trees = p.trees;
    s.maxDepth = p.maxDepth;
    s.candidateSplits = p.candidateSplits;
    s.thresholdsPerFeature = p.thresholdsPerFeature;
    s.minSamples = p.minSamplesToSplit;
    s.minGain = p.minGain;
    s.checkEvery = std::max(1, p.checkEvery);
    s.bagging = p.bagging;
    s.seed = p.seed;
    return s;
}
internal::Settings htSettings(const HoeffdingParams& p)
{
    internal::Settings s;
    s.rule = internal::Rule::Hoeffding;
    s.trees = p.trees;
    s.maxDepth = p.maxDepth;
    s.candidateSplits = p.candidateSplits;
    s.thresholdsPerFeature = p.thresholdsPerFeature;
    s.gracePeriod = std::max(1, p.gracePeriod);
    s.delta = p.delta;
    s.tieThreshold = p.tieThreshold;
    s.seed = p.seed;
    return s;
}
} // namespace

OnlineRandomForest::OnlineRandomForest(FeatureSchema schema, OnlineForestParams params)
    : mImpl(std::make_unique<internal::CandidateStatsForest>(schema, orfSettings(params)))
{
}
OnlineRandomForest::~OnlineRandomForest() = default;
void OnlineRandomForest::update(const SampleBatch& batch) { mImpl->update(batch); }
void OnlineRandomForest::predict(const float* x, size_t n, float* p) const { mImpl->predict(x, n, p); }
int OnlineRandomForest::classCount() const { return mImpl->classCount(); }
size_t OnlineRandomForest::nodeCount() const { return mImpl->nodeCount(); }

HoeffdingForest::HoeffdingForest(FeatureSchema schema, HoeffdingParams params)
    : mImpl(std::make_unique<internal::CandidateStatsForest>(schema, htSettings(params)))
{
}
HoeffdingForest::~HoeffdingForest() = default;
void HoeffdingForest::update(const SampleBatch& batch) { mImpl->update(batch); }
void HoeffdingForest::predict(const float* x, size_t n, float* p) const { mImpl->predict(x, n, p); }
int HoeffdingForest::classCount() const { return mImpl->classCount(); }
size_t HoeffdingForest::nodeCount() const { return mImpl->nodeCount(); }

} // namespace vdbpaint::bench
