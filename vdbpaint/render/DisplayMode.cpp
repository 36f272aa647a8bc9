#include "vdbpaint/render/DisplayMode.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

namespace vdbpaint {

const char* displayModeName(DisplayMode mode)
{
    switch (mode) {
    case DisplayMode::Colour: return "colour";
    case DisplayMode::Labels: return "labels";
    case DisplayMode::Blend: return "blend";
    case DisplayMode::Segments: return "segments";
    case DisplayMode::Provenance: return "provenance";
    }
    return "?";
}

DisplayMode parseDisplayMode(const std::string& name)
{
    for (DisplayMode m : {DisplayMode::Colour, DisplayMode::Labels, DisplayMode::Blend, DisplayMode::Segments, DisplayMode::Provenance})
        if (name == displayModeName(m)) return m;
    throw InputError(fmt::format("unknown display '{}' (colour, labels, blend, segments or provenance)", name));
}

} // namespace vdbpaint
