#pragma once
/// @file Unary.h
/// @brief Unary costs phi_i(l) of the CRF (paper eq. 5-9) and the sources that set them.
///
/// Every band voxel starts with the background unary of eq. (5): cost 0 for class 0 and theta_bg
/// for every other class. Sources (an enclose gesture, eq. 7-8; the forest, eq. 9) replace the
/// unary of the voxels they cover; later sources win. User-painted voxels (eq. 6) are not a
/// source: the solver clamps them to their class.

#include <openvdb/openvdb.h>

#include <array>
#include <cstdint>

namespace vdbpaint {

/// Listed classes get their cost, every other class @c otherCost (costs are -log probabilities).
struct UnaryCosts {
    static constexpr int kMaxListed = 4;
    int count = 0;
    std::array<uint8_t, kMaxListed> classes{};
    std::array<float, kMaxListed> costs{};
    float otherCost = 0.0f;
};

using LeafMask = openvdb::util::NodeMask<3>;

class UnarySource {
public:
    virtual ~UnarySource() = default;
    /// Writes the unaries of the voxels of the 8^3 leaf at @a origin that this source covers into
    /// @a costs (indexed by leaf offset) and sets their bits in @a covered. Called concurrently for
    /// different leaves.
    virtual void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const = 0;
};

} // namespace vdbpaint
