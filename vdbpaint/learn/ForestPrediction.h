#pragma once
/// @file ForestPrediction.h
/// @brief Forest predictions P_F(x_i = l | D) over a scene's band voxels, and how they enter the
/// CRF: as unaries (eq. 9) and blended into Q (eq. 14).
///
/// @code
/// const VoxelOrientedPatch vop(scene, estimateSceneFrame(scene));
/// ForestPredictionStats stats;
/// auto pf = predictBand(scene, vop, forest, &stats);          // packed top-4 P_F per band voxel
/// scene.forestLabel = predictionLabels(*pf, scene);            // "forest_label"
/// MeanFieldSolver solver(scene, params);
/// blendPredictions(scene, *pf, 0.5f);                          // eq. (14)
/// solver.addUnarySource(std::make_shared<ForestUnaries>(pf, scene.classes.size()));  // eq. (9)
/// @endcode
///
/// Layout: the predictions are an Int64Grid over the predicted voxels holding the packing of
/// scene/ClassDistribution.h (the 4 most probable classes, 8-bit probabilities), like Q: 8 bytes
/// per voxel for any number of classes. Voxels the user labelled are predicted too (forest_label
/// is the forest's own view of every band voxel), but blendPredictions leaves their Q alone and
/// the solver clamps them (eq. 6), so their labels stay the user's.

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/label/Unary.h"
#include "vdbpaint/learn/StreamingForest.h"
#include "vdbpaint/learn/VoxelOrientedPatch.h"
#include "vdbpaint/scene/Scene.h"

#include <memory>
#include <vector>

namespace vdbpaint {

struct ForestPredictionStats {
    size_t voxels = 0;    ///< voxels predicted
    double seconds = 0.0; ///< wall time, features and forest together
    double voxelsPerSecond() const { return seconds > 0 ? double(voxels) / seconds : 0.0; }
};

/// P_F at every band voxel (active sdf voxel with |sdf| < truncation),
/// leaf-parallel: each leaf's features are computed once (VoxelFeatures::computeLeaf) and the
/// forest evaluated on them as one batch. With @a classPrior (one weight per class id), P_F(l) is
/// multiplied by classPrior[l] and renormalised: the forest is trained on class-balanced samples
/// (equal numbers per class), so its leaves estimate P(x | l) up to a constant; the prior (the
/// classes' share of the labelled voxels it was trained on, see temperedPrior) turns that back
/// into P(l | x).
/// Deterministic.
/// @throw InputError when the forest's feature dimension differs from @a features'.
openvdb::Int64Grid::Ptr predictBand(const Scene& scene, const VoxelFeatures& features, const StreamingForest& forest,
                                    ForestPredictionStats* stats = nullptr, const std::vector<float>& classPrior = {});

/// The class prior predictBand multiplies in: the training labels' class shares raised to
/// @a power (0: no prior, all ones; 1: the shares as they are). The shares are those of the
/// painted scene, and on another capture a forest's leaves are less sure than on the scene they
/// came from, so the full prior (power 1) lets the big classes (wall, floor, cabinet) outvote
/// the forest where it is right about a small one; see kPriorPower.
/// @throw InputError unless @a power is in [0, 2].
std::vector<float> temperedPrior(const std::vector<float>& shares, float power);

/// Default power of temperedPrior: after mean-field, as accurate overall as 0.75 and better on
/// class-average accuracy (docs/performance.md, "Choosing predict's defaults").
constexpr float kPriorPower = 0.5f;

/// The most probable class of every predicted voxel, as an Int32 grid named "forest_label".
openvdb::Int32Grid::Ptr predictionLabels(const openvdb::Int64Grid& predictions, const Scene& scene);

/// Mean-field settings for smoothing a forest's predictions: MeanFieldParams{} with a 15 cm
/// radius (the paper's 6 cm suits spreading certain user labels; the forest's errors are voxel
/// by voxel and need a wider average to cancel), used with ForestUnaries weight
/// kPredictionUnaryWeight (the forest's -log P_F at full weight outvotes the pairwise terms);
/// measured in docs/performance.md, "Choosing predict's defaults".
MeanFieldParams predictionSmoothingParams();
constexpr float kPredictionUnaryWeight = 0.3f;

/// Eq. (9): phi_i(l) = -weight log P_F(l) at the predicted voxels. Listed classes get their cost;
/// the others share the remaining probability mass evenly over the @a classCount - listed
/// classes of the table, floored at half a quantum (1/510) so no cost is infinite.
class ForestUnaries : public UnarySource {
public:
    /// @param weight scales the costs (1 = the paper's eq. 9), > 0
    ForestUnaries(openvdb::Int64Grid::ConstPtr predictions, int classCount, float weight = 1.0f);
    void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const override;

private:
    openvdb::Int64Grid::ConstPtr mPredictions;
    int mClassCount;
    float mWeight;
};

/// Eq. (14): Q_i := gamma Q_i + (1 - gamma) P_F,i at every predicted voxel (top 4 kept); a voxel
/// without Q takes P_F. @a gamma in [0, 1]. Call MeanFieldSolver::markDirty afterwards.
void blendPredictions(Scene& scene, const openvdb::Int64Grid& predictions, float gamma);

} // namespace vdbpaint
