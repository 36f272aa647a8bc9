#pragma once
/// @file Palette.h
/// @brief The fixed, distinct default colour of each class id (0 = background/unlabeled, grey).

#include <array>
#include <cstdint>

namespace vdbpaint {

/// RGB 0..255. Ids beyond the hand-picked table get colours spread by the golden angle in hue.
std::array<uint8_t, 3> defaultClassColor(int classId);

} // namespace vdbpaint
