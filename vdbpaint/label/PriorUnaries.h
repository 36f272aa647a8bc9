#pragma once
/// @file PriorUnaries.h
/// @brief Another source's unaries with the geodesic prior (GeodesicLabels.h) added to them, so
/// that the forest's predictions (eq. 9) and the user labels' propagation both take part in one
/// solve. The solver's own sources replace each other (Unary.h); this one adds.
///
/// @code
/// auto forest = std::make_shared<ForestUnaries>(predictions, classes, 0.3f);
/// solver.addUnarySource(withGeodesicPrior(forest, geodesicLabels(scene, {}), 2.0f));
/// @endcode

#include "vdbpaint/label/Unary.h"

#include <memory>

namespace vdbpaint {

/// Where @a labels is active (the prior's class there), every class but that one costs @a cost
/// more than @a base gives it; where @a base covers nothing, the prior alone (0 for its class,
/// @a cost for the others). A prior class @a base does not list takes the place of its costliest
/// listed class when all UnaryCosts::kMaxListed are used (that class then costs what the unlisted
/// ones cost). Elsewhere @a base as it is. @a cost >= 0.
std::shared_ptr<const UnarySource> withGeodesicPrior(std::shared_ptr<const UnarySource> base, openvdb::Int32Grid::ConstPtr labels,
                                                     float cost);

} // namespace vdbpaint
