#pragma once
/// @file ClassDistribution.h
/// @brief A voxel's mean-field marginal Q_i packed into one int64: its 4 most probable classes.
///
/// Slot s (0..3) holds bits [16 s, 16 s + 16): the low byte is the class id, the high byte the
/// probability quantised to 1/255. Slots are sorted by probability, best first; unused slots are 0
/// (probability 0). Classes not listed share the remaining mass 1 - sum(listed) (the solver treats
/// it as spread over the many unlisted classes, i.e. as nearly 0 for each). 8 bytes per voxel for
/// any number of classes (ids 0..255), against 4 bytes per class for a float per class.

#include <array>
#include <cstdint>

namespace vdbpaint {

struct ClassDistribution {
    static constexpr int kSlots = 4;
    std::array<uint8_t, kSlots> classes{};
    std::array<uint8_t, kSlots> quanta{}; ///< probability * 255, rounded

    int count() const
    {
        int n = 0;
        while (n < kSlots && quanta[n] > 0) ++n;
        return n;
    }
    float probability(int slot) const { return quanta[slot] * (1.0f / 255.0f); }
    /// The MPM class (eq. 13): the most probable listed class, or -1 when nothing is listed.
    int top() const { return quanta[0] > 0 ? classes[0] : -1; }

    int64_t pack() const
    {
        uint64_t bits = 0;
        for (int s = 0; s < kSlots; ++s)
            bits |= (static_cast<uint64_t>(quanta[s]) << 8 | classes[s]) << (16 * s);
        return static_cast<int64_t>(bits);
    }
    static ClassDistribution unpack(int64_t packed)
    {
        const uint64_t bits = static_cast<uint64_t>(packed);
        ClassDistribution d;
        for (int s = 0; s < kSlots; ++s) {
            d.classes[s] = static_cast<uint8_t>(bits >> (16 * s));
            d.quanta[s] = static_cast<uint8_t>(bits >> (16 * s + 8));
        }
        return d;
    }
    /// All mass on one class (a user-labelled voxel, eq. 6).
    static int64_t certain(int classId)
    {
        ClassDistribution d;
        d.classes[0] = static_cast<uint8_t>(classId);
        d.quanta[0] = 255;
        return d.pack();
    }
};

} // namespace vdbpaint
