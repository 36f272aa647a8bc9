#pragma once
/// @file DisplayMode.h
/// @brief What the surface of a view shows (SurfaceView::compose), and its names in scripted
/// `display` events (session/EventScript.h).

#include <string>

namespace vdbpaint {

enum class DisplayMode {
    Colour, ///< the fused colour
    Labels, ///< class colours (shaded); unlabelled voxels in grey
    Blend,  ///< class colours blended half over the colour; unlabelled voxels in colour
    Segments,  ///< one colour per surface segment (scene.segment, shaded); voxels without one in grey
    Provenance ///< what set each label (scene.labelSource, scene/LabelSource.h), one colour per source, shaded
};

/// "colour", "labels", "blend", "segments", "provenance" (the names of scripted `display` events).
const char* displayModeName(DisplayMode mode);
/// The mode named @a name as displayModeName() writes it. @throw InputError for any other name.
DisplayMode parseDisplayMode(const std::string& name);

} // namespace vdbpaint
