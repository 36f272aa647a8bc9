#pragma once
/// @file Enclose.h
/// @brief The paper's "enclose" gesture (section 5.1, eq. 7-8) as a unary source.
///
/// The polygon is drawn in the image of a camera. The volume is ray-cast from that camera; a
/// foreground colour GMM is fitted to the rendered colours inside the polygon's convex hull and a
/// background GMM to the rest of the image (OpenCV EM, 5 components, RGB 0..1, seeded so the
/// result is deterministic); as in GrabCut, pixels inside that the background model explains
/// better then move to the background sample and both are refitted (3 rounds), so the colours
/// around the object inside a rough polygon do not end up in the foreground model. The bounding volume is the band voxels that project inside the
/// hull's bounding rectangle at depths within the rendered depths inside the hull, widened by the
/// truncation. There P_E(fg | a_i) = p(a_i | fg) / (p(a_i | fg) + p(a_i | bg)) (eq. 7), clamped to
/// [0.01, 0.99], gives the unary of eq. (8): -log P_E for the enclosed class, -log(1 - P_E) for
/// every other class.

#include "vdbpaint/label/StrokeFile.h"
#include "vdbpaint/label/Unary.h"
#include "vdbpaint/scene/Scene.h"

#include <memory>

namespace vdbpaint {

/// @throw InputError naming the stroke's line when the polygon sees no surface or too few pixels
/// fall inside or outside it to fit the colour models.
std::shared_ptr<const UnarySource> encloseUnary(const Scene& scene, const Stroke& stroke);

} // namespace vdbpaint
