// Streaming random forest (paper section 6.1): training and prediction speed, and accuracy on a
// non-IID stream against the reservoir-less baselines (OnlineForestBaselines.h).
//
// Data: synthetic VOP-like features of dimension 13 x 13 x 3 + 2 = 509 (507 pairable "pixels"
// N(0.5, 0.2), 3 % NaN as invalid pixels; each class shifts the mean of its own random 40 pixels
// by +-0.25; value 507 an angle in [0, pi] around one of three class-dependent means, value 508 a
// height around a class-dependent mean; both sd 0.35, so they only separate groups of classes).
//
// - BM_StreamingForestTrain/threads:N: one update() with 5000 fresh samples of 10 classes on a
//   default 8-tree forest already trained on 10 such batches; manual time = the update only.
//   Counter ms_per_5000_per_tree = wall ms per update / trees (with 1 thread: per-tree CPU time);
//   max_ms_per_update: the slowest update (store compaction included).
// - BM_StreamingForestPredict/threads:N/samples:S: predict() on S samples (2000: 4 MB of features,
//   cache-resident; 20000: 40 MB, from memory) with such a forest after 30 updates; counter
//   samples_per_second (wall clock).
// - BM_ForestNonIidClasses/classes:n: a stream where class k's 2000 samples (4 batches of 500)
//   only arrive after all samples of classes < k; held-out accuracy over all n classes (300 test
//   samples each) for StreamingForest (accuracy_srf), OnlineRandomForest (accuracy_orf),
//   HoeffdingForest (accuracy_ht), all 8 trees, 256 candidates, same split families; and, for
//   reference, StreamingForest on the same samples shuffled (accuracy_srf_iid).
#include "OnlineForestBaselines.h"

#include "vdbpaint/learn/StreamingForest.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace {

using namespace vdbpaint;

constexpr int kDimension = 13 * 13 * 3 + 2;
constexpr int kPairable = 13 * 13 * 3;
constexpr int kClasses = 10;

class Synthetic {
public:
    explicit Synthetic(uint64_t seed) : mRng(seed)
    {
        std::uniform_int_distribution<int> pixel(0, kPairable - 1);
        std::uniform_real_distribution<float> height(0.f, 2.f);
        for (int c = 0; c < kClasses; ++c) {
            for (int k = 0; k < 40; ++k) mShifts[c].push_back({pixel(mRng), (k % 2 ? 0.25f : -0.25f)});
            mAngle[c] = float(c % 3) * 1.5f;
            mHeight[c] = height(mRng);
        }
    }
    void sample(int c, float* x)
    {
        std::normal_distribution<float> noise(0.f, 1.f);
        std::uniform_real_distribution<float> u(0.f, 1.f);
        for (int d = 0; d < kPairable; ++d) x[d] = 0.5f + 0.2f * noise(mRng);
        for (const auto& [d, shift] : mShifts[c]) x[d] += shift;
        for (int d = 0; d < kPairable; ++d) {
            if (u(mRng) < 0.03f) x[d] = std::numeric_limits<float>::quiet_NaN();
        }
        x[kPairable] = std::clamp(mAngle[c] + 0.35f * noise(mRng), 0.f, 3.14159f);
        x[kPairable + 1] = mHeight[c] + 0.35f * noise(mRng);
    }
    /// @a perClass samples of each class in [0, classes), interleaved (IID order).
    SampleBatch batch(int classes, int perClass)
    {
        SampleBatch b{kDimension, {}, {}};
        std::vector<float> x(kDimension);
        for (int i = 0; i < perClass; ++i) {
            for (int c = 0; c < classes; ++c) {
                sample(c, x.data());
                b.push(x.data(), uint8_t(c));
            }
        }
        return b;
    }
    /// @a count samples of class @a c.
    SampleBatch ofClass(int c, int count)
    {
        SampleBatch b{kDimension, {}, {}};
        std::vector<float> x(kDimension);
        for (int i = 0; i < count; ++i) {
            sample(c, x.data());
            b.push(x.data(), uint8_t(c));
        }
        return b;
    }

private:
    std::mt19937_64 mRng;
    std::vector<std::pair<int, float>> mShifts[kClasses];
    float mAngle[kClasses];
    float mHeight[kClasses];
};

const FeatureSchema kSchema{kDimension, kPairable};

void BM_StreamingForestTrain(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
    Synthetic data(7);
    StreamingForest forest(kSchema, ForestParams{});
    for (int i = 0; i < 10; ++i) forest.update(data.batch(kClasses, 500));
    double total = 0, worst = 0;
    size_t n = 0;
    for (auto _ : state) {
        const SampleBatch batch = data.batch(kClasses, 500);  // 5000 samples, not timed
        const auto t0 = std::chrono::steady_clock::now();
        forest.update(batch);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        state.SetIterationTime(s);
        total += s;
        worst = std::max(worst, s);
        ++n;
    }
    state.counters["ms_per_5000_per_tree"] = benchmark::Counter(1e3 * total / double(n) / double(forest.params().trees));
    state.counters["max_ms_per_update"] = benchmark::Counter(1e3 * worst);
    state.counters["nodes_per_tree"] = benchmark::Counter(double(forest.nodeCount()) / double(forest.params().trees));
    state.counters["depth"] = benchmark::Counter(forest.depth());
    state.counters["MiB"] = benchmark::Counter(double(forest.memoryBytes()) / double(1 << 20));
}
BENCHMARK(BM_StreamingForestTrain)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(30)->Unit(benchmark::kMillisecond);

void BM_StreamingForestPredict(benchmark::State& state)
{
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
    static Synthetic data(11);
    static const StreamingForest forest = [] {
        StreamingForest f(kSchema, ForestParams{});
        for (int i = 0; i < 30; ++i) f.update(data.batch(kClasses, 500));
        return f;
    }();
    static const SampleBatch all = data.batch(kClasses, 2000);
    SampleBatch test{kDimension, {}, {}};
    for (size_t i = 0; i < size_t(state.range(1)); ++i) test.push(all.features.data() + i * kDimension, all.labels[i]);
    std::vector<float> p(test.size() * size_t(forest.classCount()));
    for (auto _ : state) {
        forest.predict(test.features.data(), test.size(), p.data());
        benchmark::DoNotOptimize(p.data());
        benchmark::ClobberMemory();
    }
    state.counters["samples_per_second"] =
        benchmark::Counter(double(test.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["nodes_per_tree"] = benchmark::Counter(double(forest.nodeCount()) / double(forest.params().trees));
}
BENCHMARK(BM_StreamingForestPredict)->ArgNames({"threads", "samples"})->ArgsProduct({{1, 2}, {2000, 20000}})->UseRealTime()->Unit(benchmark::kMillisecond);

template <typename Forest>
double accuracy(const Forest& forest, const SampleBatch& test)
{
    const size_t C = size_t(forest.classCount());
    std::vector<float> p(test.size() * C);
    forest.predict(test.features.data(), test.size(), p.data());
    size_t right = 0;
    for (size_t i = 0; i < test.size(); ++i) {
        const float* row = p.data() + i * C;
        right += size_t(std::max_element(row, row + C) - row) == test.labels[i] ? 1 : 0;
    }
    return double(right) / double(test.size());
}

void BM_ForestNonIidClasses(benchmark::State& state)
{
    const int classes = int(state.range(0));
    for (auto _ : state) {
        Synthetic data(23);
        std::vector<SampleBatch> stream;
        for (int c = 0; c < classes; ++c) {
            for (int b = 0; b < 4; ++b) stream.push_back(data.ofClass(c, 500));
        }
        const SampleBatch test = data.batch(classes, 300);

        StreamingForest srf(kSchema, ForestParams{});
        bench::OnlineRandomForest orf(kSchema, bench::OnlineForestParams{});
        bench::HoeffdingForest ht(kSchema, bench::HoeffdingParams{});
        for (const SampleBatch& b : stream) {
            srf.update(b);
            orf.update(b);
            ht.update(b);
        }
        // The same samples in a random order, same batch size.
        SampleBatch all{kDimension, {}, {}};
        for (const SampleBatch& b : stream) {
            for (size_t i = 0; i < b.size(); ++i) all.push(b.features.data() + i * kDimension, b.labels[i]);
        }
        std::vector<size_t> order(all.size());
        std::iota(order.begin(), order.end(), size_t(0));
        std::shuffle(order.begin(), order.end(), std::mt19937_64(5));
        StreamingForest iid(kSchema, ForestParams{});
        for (size_t start = 0; start < order.size(); start += 500) {
            SampleBatch b{kDimension, {}, {}};
            for (size_t i = start; i < std::min(order.size(), start + 500); ++i) {
                b.push(all.features.data() + order[i] * kDimension, all.labels[order[i]]);
            }
            iid.update(b);
        }
        state.counters["accuracy_srf"] = benchmark::Counter(accuracy(srf, test));
        state.counters["accuracy_orf"] = benchmark::Counter(accuracy(orf, test));
        state.counters["accuracy_ht"] = benchmark::Counter(accuracy(ht, test));
        state.counters["accuracy_srf_iid"] = benchmark::Counter(accuracy(iid, test));
        state.counters["nodes_srf"] = benchmark::Counter(double(srf.nodeCount()));
        state.counters["nodes_orf"] = benchmark::Counter(double(orf.nodeCount()));
        state.counters["nodes_ht"] = benchmark::Counter(double(ht.nodeCount()));
    }
}
BENCHMARK(BM_ForestNonIidClasses)->ArgName("classes")->DenseRange(2, 10, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

} // namespace
