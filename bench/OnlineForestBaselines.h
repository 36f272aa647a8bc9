#pragma once
/// @file OnlineForestBaselines.h
/// @brief Benchmark-only baselines for StreamingForest: two online forests without reservoirs.
///
/// Both keep, at every leaf, a fixed set of candidate splits (the same families as
/// StreamingForest: internal::drawSplitFeature, candidateSplits / thresholdsPerFeature features
/// with thresholdsPerFeature thresholds each) and for each candidate the class histograms of the
/// samples it sent left and right: candidateSplits x 2 x classCount floats per leaf. A
/// candidate's threshold is its feature's value at the leaf's j-th arriving sample (j: its index
/// among its feature's thresholds; the next one when that value is NaN), as thresholds must come
/// from the data when feature ranges are unknown; a candidate collects statistics from then on.
/// When a leaf splits, its children get fresh candidates with empty statistics, and their class
/// histograms start from the chosen candidate's left / right histograms; everything else the
/// leaf saw is thrown away (the reservoir-less behaviour the paper improves on).
///
/// - OnlineRandomForest (Saffari et al. 2009): each tree counts each sample k ~ Poisson(1) times
///   (online bagging; k = 0 skips it); a leaf splits when it has counted >= minSamplesToSplit and
///   its best candidate's information gain (bits) exceeds minGain, checked every checkEvery
///   arrivals.
/// - HoeffdingForest (Domingos & Hulten 2000, VFDT): every tree sees every sample; every
///   gracePeriod arrivals a leaf compares the best gain G1 of its best feature with G2 of the
///   second-best feature (each at its best threshold) and splits when G1 > 0 and G1 - G2 > eps
///   or eps < tieThreshold, eps = sqrt(R^2 ln(1/delta) / (2 n)), R = log2(max(2, classCount)),
///   n the samples the leaf has seen.
///
/// Both predict the normalised class histogram of the leaf reached (uniform when empty),
/// averaged over trees, with the same interface as StreamingForest. Updates are TBB-parallel
/// over trees and deterministic for a seed.

#include "vdbpaint/learn/StreamingForest.h"

#include <memory>

namespace vdbpaint::bench {

struct OnlineForestParams {
    int trees = 8;
    int maxDepth = 20;
    int candidateSplits = 256;     ///< candidate (feature, threshold) pairs per leaf
    int thresholdsPerFeature = 8;
    int minSamplesToSplit = 64;    ///< Saffari's alpha (Poisson-weighted count)
    double minGain = 0.01;         ///< Saffari's beta, bits
    int checkEvery = 10;           ///< arrivals between split checks once alpha is reached
    bool bagging = true;           ///< online bagging, k ~ Poisson(1)
    uint64_t seed = 1;
};

struct HoeffdingParams {
    int trees = 8;
    int maxDepth = 20;
    int candidateSplits = 256;
    int thresholdsPerFeature = 8;
    int gracePeriod = 200;         ///< n_min: arrivals between split checks
    double delta = 1e-6;           ///< 1 - confidence of the bound
    double tieThreshold = 0.05;    ///< tau, bits
    uint64_t seed = 1;
};

namespace internal {
class CandidateStatsForest;
}

class OnlineRandomForest {
public:
    OnlineRandomForest(FeatureSchema schema, OnlineForestParams params = {});
    ~OnlineRandomForest();
    void update(const SampleBatch& batch);
    void predict(const float* features, size_t count, float* probabilities) const;
    int classCount() const;
    size_t nodeCount() const;

private:
    std::unique_ptr<internal::CandidateStatsForest> mImpl;
};

class HoeffdingForest {
public:
    HoeffdingForest(FeatureSchema schema, HoeffdingParams params = {});
    ~HoeffdingForest();
    void update(const SampleBatch& batch);
    void predict(const float* features, size_t count, float* probabilities) const;
    int classCount() const;
    size_t nodeCount() const;

private:
    std::unique_ptr<internal::CandidateStatsForest> mImpl;
};

} // namespace vdbpaint::bench
