#include "vdbpaint/learn/PredictionSmoothing.h"

#include "vdbpaint/label/MeanFieldSolver.h"
#include "vdbpaint/label/PriorUnaries.h"
#include "vdbpaint/learn/ForestPrediction.h"

namespace vdbpaint {

bool hasUserLabels(const Scene& scene) { return scene.userLabel && scene.userLabel->activeVoxelCount() > 0; }

PredictionDefaults predictionDefaults(const Scene& scene)
{
    if (hasUserLabels(scene)) return {MeanFieldParams{}.radius, 1.0f};
    return {predictionSmoothingParams().radius, kPredictionUnaryWeight};
}

std::shared_ptr<const UnarySource> predictionUnaries(const Scene& scene, openvdb::Int64Grid::ConstPtr predictions, float forestWeight,
                                                     double priorWeight, const GeodesicParams& geodesic)
{
    std::shared_ptr<const UnarySource> forest =
        std::make_shared<ForestUnaries>(std::move(predictions), static_cast<int>(scene.classes.size()), forestWeight);
    if (!hasUserLabels(scene) || priorWeight <= 0.0) return forest;
    return withGeodesicPrior(forest, geodesicLabels(scene, geodesic), static_cast<float>(priorWeight));
}

} // namespace vdbpaint
