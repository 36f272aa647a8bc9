// Feature comparison (paper section 7.3, Table III): the same streaming forest with the VOP and
// with the three simpler features of BaselineFeatures.h, trained on one ScanNet scan and scored on
// another scan of the same room.
//
// Data: the shared data set scannet-scene0000: scene0000_00.labels.ply
// (training) and scene0000_01.labels.ply (test), each imported with ImportParams{} (2 cm voxels,
// 8 cm truncation; "gt_label" from the NYU40 vertex labels, class table nyu40-classes.txt), each
// with its own estimated SceneFrame. Without the data every benchmark is skipped with an error.
//
// BM_FeatureComparison/<kind> (kind: vop, vop_paper, box_colour_difference, colour_probe,
// depth_probe; the default parameters of VopParams / BoxPairParams / ProbeParams, and
// paperVopParams() for vop_paper: the paper's 13 x 13 pixels of 1 cm without the geometric context):
// - Training: StreamingForest with default ForestParams (8 trees, seed 1) and the feature's schema
//   schema() (dimension, pairable, grouped). Each epoch draws 1000 voxels per class (TrainingSampler
//   on scene0000_00's gt_label, seed 1: min(1000, class size) of every class present), computes
//   their features and calls forest.update() once with them. 60 epochs (about 18 000 samples of
//   23 classes each, 1.09 M in all); the four benchmarks take about 70 s on 2 shared cores. The
//   environment variable VDBPAINT_FEATURE_EPOCHS overrides the count. With at most 4 splits per
//   tree per update, the epochs bound the trees (60: about 240 leaves each).
// - Prediction: predictBand() over every band voxel of scene0000_01 (features computed leaf by
//   leaf, forest on each leaf's batch), with classPrior = the class shares of the labelled
//   voxels of scene0000_00's gt_label (TrainingSampler::classSizes() normalised to sum 1): the
//   forest is trained class-balanced, the prior turns its P(x | l) back into P(l | x) (see
//   ForestPrediction.h). Then predictionLabels() and evaluateLabels() against scene0000_01's
//   gt_label (voxels with a ground-truth class != 0; classes averaged over those present there,
//   so classes never seen in training count as 0).
// Counters: accuracy, class_average, mean_iou (fractions 0..1), coverage, train_s (wall seconds of
// all epochs: draws, feature computation and updates), update_s (forest.update() alone),
// predict_s and predict_voxels_per_s (predictBand wall time, features included, and band voxels
// per second), samples (passed to the forest), nodes_per_tree, epochs. Time column: wall clock of
// training + prediction + evaluation.
#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/learn/BaselineFeatures.h"
#include "vdbpaint/learn/ForestPrediction.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/learn/StreamingForest.h"
#include "vdbpaint/learn/TrainingSampler.h"
#include "vdbpaint/learn/VoxelOrientedPatch.h"
#include "vdbpaint/scene/ClassTable.h"
#include "vdbpaint/scene/ScanImport.h"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace vdbpaint;

constexpr int kDefaultEpochs = 60;
constexpr int kPerClass = 1000;

enum class FeatureKind { Vop, VopPaper, BoxColourDifference, ColourProbe, DepthProbe };

int epochs()
{
    if (const char* text = std::getenv("VDBPAINT_FEATURE_EPOCHS")) {
        const int n = std::atoi(text);
        if (n >= 1) return n;
    }
    return kDefaultEpochs;
}

struct ScanPair {
    std::optional<Scene> train, test;
    SceneFrame trainFrame, testFrame;
    std::string error; ///< non-empty: the data could not be loaded
};

std::optional<Scene> importLabelled(const std::filesystem::path& ply, const ClassTable& classes)
{
    Scene scene = importScan(readPly(ply), ImportParams{});
    scene.classes = classes;
    if (!scene.gtLabel) return std::nullopt;
    return scene;
}

const ScanPair& scans()
{
    static const ScanPair pair = [] {
        ScanPair p;
        const std::filesystem::path dir = std::filesystem::path(VDBPAINT_SOURCE_DIR) / ".." / "shared" / "data" / "scannet-scene0000";
        const std::filesystem::path train = dir / "scene0000_00.labels.ply", test = dir / "scene0000_01.labels.ply",
                                    table = dir / "nyu40-classes.txt";
        if (!std::filesystem::exists(train) || !std::filesystem::exists(test) || !std::filesystem::exists(table)) {
            p.error = "FeatureComparison needs ../shared/data/scannet-scene0000 (scene0000_00/_01.labels.ply, nyu40-classes.txt)";
            return p;
        }
        try {
            const ClassTable classes = ClassTable::read(table);
            p.train = importLabelled(train, classes);
            p.test = importLabelled(test, classes);
            if (!p.train || !p.test) {
                p.error = "FeatureComparison: a scan in ../shared/data/scannet-scene0000 has no labels";
                return p;
            }
            p.trainFrame = estimateSceneFrame(*p.train);
            p.testFrame = estimateSceneFrame(*p.test);
        } catch (const std::exception& e) {
            p.error = std::string("FeatureComparison: loading ../shared/data/scannet-scene0000 failed: ") + e.what();
        }
        return p;
    }();
    return pair;
}

std::unique_ptr<VoxelFeatures> makeFeatures(FeatureKind kind, const Scene& scene, const SceneFrame& frame)
{
    switch (kind) {
    case FeatureKind::Vop: return std::make_unique<VoxelOrientedPatch>(scene, frame);
    case FeatureKind::VopPaper: return std::make_unique<VoxelOrientedPatch>(scene, frame, paperVopParams());
    case FeatureKind::BoxColourDifference: return std::make_unique<BoxColourDifference>(scene, frame);
    case FeatureKind::ColourProbe: return std::make_unique<ColourProbe>(scene, frame);
    case FeatureKind::DepthProbe: return std::make_unique<DepthProbe>(scene, frame);
    }
    return nullptr;
}

double secondsSince(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void BM_FeatureComparison(benchmark::State& state, FeatureKind kind)
{
    const ScanPair& data = scans();
    if (!data.error.empty()) {
        state.SkipWithError(data.error.c_str());
        return;
    }
    const int epochCount = epochs();
    for (auto _ : state) {
        const std::unique_ptr<VoxelFeatures> trainFeatures = makeFeatures(kind, *data.train, data.trainFrame);
        const std::unique_ptr<VoxelFeatures> testFeatures = makeFeatures(kind, *data.test, data.testFrame);
        const FeatureSchema schema = trainFeatures->schema();

        // Training: class-balanced draws from the ground truth of scene0000_00, one update each.
        TrainingSampler sampler(*data.train->gtLabel, TrainingSamplerParams{kPerClass, 1});
        StreamingForest forest(schema, ForestParams{});
        const auto trainStart = std::chrono::steady_clock::now();
        double updateSeconds = 0.0;
        for (int epoch = 0; epoch < epochCount; ++epoch) {
            const LabelledVoxels draw = sampler.draw();
            SampleBatch batch{schema.dimension, {}, draw.labels};
            batch.features.resize(draw.size() * size_t(schema.dimension));
            trainFeatures->compute(draw.voxels, batch.features.data());
            const auto updateStart = std::chrono::steady_clock::now();
            forest.update(batch);
            updateSeconds += secondsSince(updateStart);
        }
        const double trainSeconds = secondsSince(trainStart);

        // The prior: each class's share of the labelled training voxels.
        const std::vector<size_t> sizes = sampler.classSizes();
        const double labelled = double(std::accumulate(sizes.begin(), sizes.end(), size_t(0)));
        std::vector<float> prior;
        for (size_t n : sizes) prior.push_back(float(double(n) / labelled));
        while (!prior.empty() && prior.back() == 0.0f) prior.pop_back();
        forest.setClassPrior(prior);

        // Prediction on scene0000_01 and its score.
        ForestPredictionStats stats;
        const openvdb::Int64Grid::Ptr predictions = predictBand(*data.test, *testFeatures, forest, &stats, forest.classPrior());
        const openvdb::Int32Grid::Ptr labels = predictionLabels(*predictions, *data.test);
        const LabelScores scores = evaluateLabels(*labels, *data.test->gtLabel);

        state.counters["accuracy"] = benchmark::Counter(scores.overallAccuracy);
        state.counters["class_average"] = benchmark::Counter(scores.classAverageAccuracy);
        state.counters["mean_iou"] = benchmark::Counter(scores.meanIoU);
        state.counters["coverage"] = benchmark::Counter(scores.coverage);
        state.counters["train_s"] = benchmark::Counter(trainSeconds);
        state.counters["update_s"] = benchmark::Counter(updateSeconds);
        state.counters["predict_s"] = benchmark::Counter(stats.seconds);
        state.counters["predict_voxels_per_s"] = benchmark::Counter(stats.voxelsPerSecond());
        state.counters["samples"] = benchmark::Counter(double(forest.samplesSeen()));
        state.counters["nodes_per_tree"] = benchmark::Counter(double(forest.nodeCount()) / double(forest.params().trees));
        state.counters["epochs"] = benchmark::Counter(epochCount);
        state.SetLabel(trainFeatures->name() + ": " + std::to_string(sampler.classCount()) + " training classes; " +
                       std::to_string(scores.classes.size()) + " test classes");
    }
}

BENCHMARK_CAPTURE(BM_FeatureComparison, vop, FeatureKind::Vop)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeatureComparison, vop_paper, FeatureKind::VopPaper)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeatureComparison, box_colour_difference, FeatureKind::BoxColourDifference)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeatureComparison, colour_probe, FeatureKind::ColourProbe)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeatureComparison, depth_probe, FeatureKind::DepthProbe)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);

} // namespace
