#pragma once
/// @file LabelEvaluation.h
/// @brief Scores a label grid against ground truth, voxel by voxel (index space: both grids must
/// share one transform).
///
/// The evaluated voxels are the active ground-truth voxels with a class other than 0. A prediction
/// that is absent (inactive) or 0 there is wrong and uncovered. Per class c, over the evaluated
/// voxels: accuracy (recall) = TP / gt voxels of c; IoU = TP / (TP + FP + FN), where FP are voxels
/// predicted c whose ground truth is another class. The averages run over the classes present in
/// the ground truth.

#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace vdbpaint {

struct ClassScore {
    int id = 0;
    size_t gtVoxels = 0;  ///< evaluated voxels whose ground truth is this class
    size_t predicted = 0; ///< evaluated voxels predicted as this class
    size_t correct = 0;   ///< both
    double accuracy = 0;  ///< correct / gtVoxels (recall)
    double iou = 0;       ///< correct / (gtVoxels + predicted - correct)
};

struct LabelScores {
    size_t evaluated = 0; ///< voxels with a ground-truth class other than 0
    size_t covered = 0;   ///< of those, predicted label != 0
    size_t correct = 0;   ///< of those, predicted label == ground truth
    double overallAccuracy = 0;      ///< correct / evaluated
    double classAverageAccuracy = 0; ///< mean of the classes' accuracy
    double meanIoU = 0;              ///< mean of the classes' IoU
    double coverage = 0;             ///< covered / evaluated
    std::vector<ClassScore> classes; ///< the ground-truth classes, by id
};

/// Leaf by leaf over @a groundTruth, TBB-parallel. All figures are 0 when nothing is evaluated.
LabelScores evaluateLabels(const openvdb::Int32Grid& predicted, const openvdb::Int32Grid& groundTruth);

} // namespace vdbpaint
