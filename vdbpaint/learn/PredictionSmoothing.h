#pragma once
/// @file PredictionSmoothing.h
/// @brief How predict smooths the forest's predictions with mean-field, which depends on whether
/// the scene was painted:
/// - unpainted (a rescan, a room nobody painted): predictionSmoothingParams()' 15 cm and the
///   forest's unaries at kPredictionUnaryWeight (ForestPrediction.h);
/// - painted (user labels in it): label's 6 cm (MeanFieldParams{}), the forest at eq. 9's weight 1,
///   and the geodesic prior of the strokes added to the forest's unaries (label/PriorUnaries.h),
///   so that the final labels keep what the strokes propagate where the forest is unsure.
/// Measured in docs/learning.md ("What moved the figures").
///
/// @code
/// const PredictionDefaults d = predictionDefaults(scene);
/// MeanFieldParams params = predictionSmoothingParams();
/// params.radius = d.radius;
/// MeanFieldSolver solver(scene, params);
/// solver.addUnarySource(predictionUnaries(scene, predictions, d.unaryWeight, 2.0, GeodesicParams{}));
/// @endcode

#include "vdbpaint/label/GeodesicLabels.h"
#include "vdbpaint/label/Unary.h"
#include "vdbpaint/scene/Scene.h"

#include <memory>

namespace vdbpaint {

/// Whether @a scene holds user labels (strokes).
bool hasUserLabels(const Scene& scene);

struct PredictionDefaults {
    double radius;     ///< metres, the mean-field neighbourhood
    float unaryWeight; ///< scale of the forest's -log P_F
};

/// predict's defaults for @a scene, as the file comment says.
PredictionDefaults predictionDefaults(const Scene& scene);

/// The forest's unaries (eq. 9, scaled by @a forestWeight) for @a predictions (predictBand's
/// packed distributions); where @a scene has user labels and @a priorWeight > 0, with the geodesic
/// prior of those labels (@a geodesic, cost @a priorWeight) added. The solver that uses them
/// should have thetaGeodesic 0, or it would make the prior a second time.
std::shared_ptr<const UnarySource> predictionUnaries(const Scene& scene, openvdb::Int64Grid::ConstPtr predictions, float forestWeight,
                                                     double priorWeight, const GeodesicParams& geodesic);

} // namespace vdbpaint
