#pragma once
/// @file Training.h
/// @brief Training a StreamingForest on the labels of one or more scenes (the `train` command).
///
/// @code
/// TrainingParams params;                                   // 8 trees, 1000 voxels per class per epoch
/// TrainingReport report;
/// StreamingForest forest = trainForest({&scene}, {frame}, params, &report);
/// @endcode
///
/// Each epoch draws a class-balanced sample from every scene's `label` grid (TrainingSampler:
/// the mean-field labels, user strokes included), computes the features of those voxels
/// (VoxelOrientedPatch of that scene, with its SceneFrame) and trains the forest on them as one
/// batch; the next epoch's batch is drawn on a second thread meanwhile (an interactive caller
/// that must keep predicting uses BackgroundTrainer instead). Each update splits at most
/// ForestParams::maxSplitsPerUpdate leaves per tree, so the number of epochs bounds the size of
/// the trees: batchForestParams() splits 128 per epoch where a live session splits the paper's 4
/// per update over thousands of updates.

#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/learn/StreamingForest.h"
#include "vdbpaint/learn/VoxelOrientedPatch.h"
#include "vdbpaint/scene/Scene.h"

#include <functional>
#include <vector>

namespace vdbpaint {

/// Which voxels the forest learns from.
enum class TrainingSource {
    Labels,    ///< every labelled voxel of the `label` grid (strokes and propagation)
    User,      ///< the user's strokes only (`user_label`)
    Confident  ///< the strokes and the propagated voxels whose Q gives their label >= minConfidence
};

/// The forest a batch of epochs grows: 128 leaves split per tree per epoch, 256
/// samples per leaf. 100 epochs of the paper's 4 splits leave trees of about 800 nodes, too small
/// for a room of 23 classes (docs/learning.md); the smaller reservoir bounds the memory of the
/// bigger trees (`train` on a ScanNet room about 2 GB).
inline ForestParams batchForestParams()
{
    ForestParams p;
    p.maxSplitsPerUpdate = 128;
    p.reservoirSize = 256;
    return p;
}

/// The features `train` computes: VopParams' with the shape blocks at 16, 48 and 80 cm (1, 3
/// and 5 leaves). On the ScanNet rooms they beat the 16 cm blocks alone on the painted room, its
/// rescan and new rooms; on the synthetic room of the main job, whose second rendering sees it
/// from nearer, they are worse, so main-job.sh asks for 1 (docs/learning.md).
inline VopParams batchVopParams()
{
    VopParams p;
    p.contextBlocks = {1, 3, 5};
    return p;
}

struct TrainingParams {
    ForestParams forest = batchForestParams();
    VopParams features = batchVopParams();
    TrainingSource source = TrainingSource::Labels;
    float minConfidence = 0.9f; ///< for TrainingSource::Confident, 0..1
    int perClass = 1000; ///< voxels per class per scene per epoch (the paper: 1000)
    int epochs = 100;    ///< forest updates, >= 1
};

struct TrainingReport {
    size_t samples = 0;             ///< samples passed to the forest
    int classes = 0;                ///< classes present in the labels
    /// Share of each class id among the labelled voxels of all scenes (sums to 1): the prior that
    /// undoes the class balancing of the samples (see predictBand).
    std::vector<float> classPrior;
    double featureSeconds = 0.0;    ///< computing features (overlaps training)
    double trainSeconds = 0.0;      ///< inside StreamingForest::update, all epochs
    /// The training figure: update time per 5000 samples per tree, ms.
    double msPer5000PerTree(int trees) const
    {
        return samples ? trainSeconds * 1e3 / (double(samples) / 5000.0) / trees : 0.0;
    }
};

/// @throw InputError when @a scene lacks the grids params.source needs (or minConfidence is out of
/// range); no grid is copied.
void requireTrainingGrids(const Scene& scene, const TrainingParams& params);

/// The labels @a scene contributes under @a params.source (a new grid for Confident; the scene's
/// own otherwise). @throw InputError as requireTrainingGrids.
openvdb::Int32Grid::ConstPtr trainingLabels(const Scene& scene, const TrainingParams& params);

/// Trains a forest on @a scenes (each needs the grids of params.source) with their frames (same order).
/// @a progress(epoch, epochs) is called after each epoch is queued.
/// @throw InputError when a scene has no labels or the sizes of @a scenes and @a frames differ.
StreamingForest trainForest(const std::vector<const Scene*>& scenes, const std::vector<SceneFrame>& frames,
                            const TrainingParams& params, TrainingReport* report = nullptr,
                            const std::function<void(int, int)>& progress = {});

} // namespace vdbpaint
