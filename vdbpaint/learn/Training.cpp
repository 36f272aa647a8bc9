#include "vdbpaint/learn/Training.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/learn/TrainingSampler.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <future>
#include <numeric>

namespace vdbpaint {

void requireTrainingGrids(const Scene& scene, const TrainingParams& params)
{
    switch (params.source) {
    case TrainingSource::User:
        if (!scene.userLabel) throw InputError("the scene has no 'user_label' grid (no strokes) to train on");
        return;
    case TrainingSource::Confident:
        if (!scene.label || !scene.labelQ) throw InputError("training on confident labels needs the 'label' and 'label_q' grids (run label first)");
        if (!(params.minConfidence >= 0.0f && params.minConfidence <= 1.0f))
            throw InputError(fmt::format("the training confidence must be in [0, 1] (got {})", params.minConfidence));
        return;
    default:
        if (!scene.label) throw InputError("the scene has no 'label' grid to train on (run label first)");
    }
}

openvdb::Int32Grid::ConstPtr trainingLabels(const Scene& scene, const TrainingParams& params)
{
    requireTrainingGrids(scene, params);
    if (params.source == TrainingSource::User) return scene.userLabel;
    if (params.source == TrainingSource::Labels) return scene.label;
    openvdb::Int32Grid::Ptr out = scene.label->deepCopy();
    const openvdb::Int64Grid::ConstAccessor q = scene.labelQ->getConstAccessor();
    const openvdb::Int32Tree* user = scene.userLabel ? &scene.userLabel->tree() : nullptr;
    for (auto it = out->beginValueOn(); it; ++it) {
        if (user && user->getValue(it.getCoord()) > 0) continue;
        int64_t packed = 0;
        const ClassDistribution d = q.probeValue(it.getCoord(), packed) ? ClassDistribution::unpack(packed) : ClassDistribution{};
        if (!(d.top() == *it && d.probability(0) >= params.minConfidence)) it.setValueOff();
    }
    return out;
}

StreamingForest trainForest(const std::vector<const Scene*>& scenes, const std::vector<SceneFrame>& frames,
                            const TrainingParams& params, TrainingReport* report, const std::function<void(int, int)>& progress)
{
    if (scenes.empty() || scenes.size() != frames.size()) throw InputError("trainForest: give one frame per scene, at least one scene");
    if (params.epochs < 1) throw InputError(fmt::format("training epochs must be >= 1 (got {})", params.epochs));
    std::vector<std::unique_ptr<VoxelOrientedPatch>> features;
    std::vector<TrainingSampler> samplers;
    int classes = 0;
    for (size_t s = 0; s < scenes.size(); ++s) {
        const openvdb::Int32Grid::ConstPtr labels = trainingLabels(*scenes[s], params);
        features.push_back(std::make_unique<VoxelOrientedPatch>(*scenes[s], frames[s], params.features));
        TrainingSamplerParams sp;
        sp.perClass = params.perClass;
        sp.seed = params.forest.seed + 7919 * s;
        samplers.emplace_back(*labels, sp);
        classes = std::max(classes, samplers.back().classCount());
    }
    if (classes == 0) throw InputError("the label grids hold no labelled voxel to train on");
    std::vector<double> voxelsPerClass(256, 0.0);
    for (const TrainingSampler& sampler : samplers) {
        const std::vector<size_t> sizes = sampler.classSizes();
        for (size_t id = 0; id < sizes.size(); ++id) voxelsPerClass[id] += double(sizes[id]);
    }
    const FeatureSchema schema = features.front()->schema();

    StreamingForest forest(schema, params.forest);
    TrainingReport r;
    r.classes = classes;
    const double labelled = std::accumulate(voxelsPerClass.begin(), voxelsPerClass.end(), 0.0);
    for (double n : voxelsPerClass) r.classPrior.push_back(static_cast<float>(n / labelled));
    while (!r.classPrior.empty() && r.classPrior.back() == 0.0f) r.classPrior.pop_back();
    const auto drawBatch = [&] {
        const auto start = std::chrono::steady_clock::now();
        SampleBatch batch;
        batch.dimension = schema.dimension;
        std::vector<float> rows;
        for (size_t s = 0; s < scenes.size(); ++s) {
            const LabelledVoxels draw = samplers[s].draw();
            rows.resize(draw.size() * size_t(schema.dimension));
            features[s]->compute(draw.voxels, rows.data());
            batch.features.insert(batch.features.end(), rows.begin(), rows.end());
            batch.labels.insert(batch.labels.end(), draw.labels.begin(), draw.labels.end());
        }
        r.featureSeconds += secondsSince(start);
        return batch;
    };
    // The next epoch's batch is drawn on another thread while the forest trains on this one.
    SampleBatch batch = drawBatch();
    for (int epoch = 0; epoch < params.epochs; ++epoch) {
        std::future<SampleBatch> next;
        if (epoch + 1 < params.epochs) next = std::async(std::launch::async, drawBatch);
        const auto start = std::chrono::steady_clock::now();
        forest.update(batch);
        r.trainSeconds += secondsSince(start);
        r.samples += batch.size();
        if (progress) progress(epoch + 1, params.epochs);
        if (next.valid()) batch = next.get();
    }
    forest.setClassPrior(r.classPrior);
    forest.setFeatureLayout(vopLayout(params.features));
    forest.setClassTableText(scenes.front()->classes.toText());
    if (report) *report = r;
    return forest;
}

} // namespace vdbpaint
