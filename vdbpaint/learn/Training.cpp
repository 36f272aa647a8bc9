#include "vdbpaint/learn/Training.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/TrainingSampler.h"

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <future>
#include <numeric>

namespace vdbpaint {

StreamingForest trainForest(const std::vector<const Scene*>& scenes, const std::vector<SceneFrame>& frames,
                            const TrainingParams& params, TrainingReport* report, const std::function<void(int, int)>& progress)
{
    if (scenes.empty() || scenes.size() != frames.size()) throw InputError("trainForest: give one frame per scene, at least one scene");
    if (params.epochs < 1) throw InputError(fmt::format("training epochs must be >= 1 (got {})", params.epochs));
    std::vector<std::unique_ptr<VoxelOrientedPatch>> features;
    std::vector<TrainingSampler> samplers;
    int classes = 0;
    for (size_t s = 0; s < scenes.size(); ++s) {
        if (!scenes[s]->label) throw InputError(fmt::format("scene {} has no 'label' grid to train on (run label first)", s + 1));
        features.push_back(std::make_unique<VoxelOrientedPatch>(*scenes[s], frames[s], params.features));
        TrainingSamplerParams sp;
        sp.perClass = params.perClass;
        sp.seed = params.forest.seed + 7919 * s;
        samplers.emplace_back(*scenes[s]->label, sp);
        classes = std::max(classes, samplers.back().classCount());
    }
    if (classes == 0) throw InputError("the label grids hold no labelled voxel to train on");
    std::vector<double> voxelsPerClass(256, 0.0);
    for (const TrainingSampler& sampler : samplers) {
        const std::vector<size_t> sizes = sampler.classSizes();
        for (size_t id = 0; id < sizes.size(); ++id) voxelsPerClass[id] += double(sizes[id]);
    }
    const FeatureSchema schema{features.front()->dimension(), features.front()->pairable()};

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
        r.featureSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return batch;
    };
    // The next epoch's batch is drawn on another thread while the forest trains on this one.
    SampleBatch batch = drawBatch();
    for (int epoch = 0; epoch < params.epochs; ++epoch) {
        std::future<SampleBatch> next;
        if (epoch + 1 < params.epochs) next = std::async(std::launch::async, drawBatch);
        const auto start = std::chrono::steady_clock::now();
        forest.update(batch);
        r.trainSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        r.samples += batch.size();
        if (progress) progress(epoch + 1, params.epochs);
        if (next.valid()) batch = next.get();
    }
    forest.setClassPrior(r.classPrior);
    if (report) *report = r;
    return forest;
}

} // namespace vdbpaint
