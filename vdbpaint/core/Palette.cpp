#include "vdbpaint/core/Palette.h"

#include <cmath>

namespace vdbpaint {

std::array<uint8_t, 3> defaultClassColor(int classId)
{
    // Kelly's colours of maximum contrast (minus white and black), a common labelling palette.
    static const std::array<uint8_t, 3> table[] = {
        {128, 128, 128}, {230, 25, 75},  {60, 180, 75},   {255, 225, 25}, {0, 130, 200},  {245, 130, 48},
        {145, 30, 180},  {70, 240, 240}, {240, 50, 230},  {210, 245, 60}, {250, 190, 212}, {0, 128, 128},
        {220, 190, 255}, {170, 110, 40}, {255, 250, 200}, {128, 0, 0},    {170, 255, 195}, {128, 128, 0},
        {255, 215, 180}, {0, 0, 128}};
    constexpr int n = sizeof(table) / sizeof(table[0]);
    if (classId >= 0 && classId < n) return table[classId];
    const double hue = std::fmod(classId * 137.508, 360.0) / 60.0;
    const double x = 1.0 - std::abs(std::fmod(hue, 2.0) - 1.0);
    double r = 0, g = 0, b = 0;
    switch (static_cast<int>(hue) % 6) {
    case 0: r = 1; g = x; break;
    case 1: r = x; g = 1; break;
    case 2: g = 1; b = x; break;
    case 3: g = x; b = 1; break;
    case 4: r = x; b = 1; break;
    default: r = 1; b = x; break;
    }
    const auto q = [](double c) { return static_cast<uint8_t>(40 + 200 * c); };
    return {q(r), q(g), q(b)};
}

} // namespace vdbpaint
