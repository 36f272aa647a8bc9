#include "vdbpaint/label/PriorUnaries.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <cmath>

namespace vdbpaint {

namespace internal {

/// Adds @a cost to every class of @a u but @a prior; where @a u does not list @a prior, lists it
/// at the unlisted cost, in a free slot or else in place of the costliest listed class.
void addPriorCost(UnaryCosts& u, uint8_t prior, float cost)
{
    int own = -1;
    for (int s = 0; s < u.count; ++s) {
        if (u.classes[s] == prior) own = s;
        else u.costs[s] += cost;
    }
    if (own < 0) {
        int slot = u.count;
        if (slot == UnaryCosts::kMaxListed) {
            slot = 0;
            for (int s = 1; s < u.count; ++s)
                if (u.costs[s] > u.costs[slot]) slot = s;
        }
        else ++u.count;
        u.classes[slot] = prior;
        u.costs[slot] = u.otherCost;
    }
    u.otherCost += cost;
}

class PriorOnTopSource : public UnarySource {
public:
    PriorOnTopSource(std::shared_ptr<const UnarySource> base, openvdb::Int32Grid::ConstPtr labels, float cost)
        : mBase(std::move(base)), mLabels(std::move(labels)), mCost(cost)
    {
    }

    void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const override
    {
        mBase->leafUnaries(origin, costs, covered);
        const auto* leaf = mLabels->tree().probeConstLeaf(origin);
        if (!leaf) return;
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            const auto n = it.pos();
            const uint8_t prior = static_cast<uint8_t>(*it);
            UnaryCosts& u = costs[n];
            if (!covered.isOn(n)) {
                u = UnaryCosts{};
                u.count = 1;
                u.classes[0] = prior;
                u.otherCost = mCost;
                covered.setOn(n);
            }
            else addPriorCost(u, prior, mCost);
        }
    }

private:
    std::shared_ptr<const UnarySource> mBase;
    openvdb::Int32Grid::ConstPtr mLabels;
    float mCost;
};

} // namespace internal

std::shared_ptr<const UnarySource> withGeodesicPrior(std::shared_ptr<const UnarySource> base, openvdb::Int32Grid::ConstPtr labels,
                                                     float cost)
{
    if (!base || !labels) throw InputError("withGeodesicPrior: a base source and a label grid are needed");
    if (!(cost >= 0.0f) || !std::isfinite(cost)) throw InputError(fmt::format("the geodesic prior's cost must be >= 0, got {}", cost));
    return std::make_shared<internal::PriorOnTopSource>(std::move(base), std::move(labels), cost);
}

} // namespace vdbpaint
