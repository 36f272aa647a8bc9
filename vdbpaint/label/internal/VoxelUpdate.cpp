#include "vdbpaint/label/internal/VoxelUpdate.h"

#include "vdbpaint/scene/ClassDistribution.h"

#include <algorithm>
#include <cmath>

namespace vdbpaint::internal {

namespace {

/// exp(x) for x <= 0, an energy relative to the best: the best itself (x = 0, usually one of the
/// few terms) costs no call, and std::exp(0) is 1 exactly, so the result is the same.
inline float expRelative(float x) { return x == 0.0f ? 1.0f : std::exp(x); }

/// Appends the classes @a unary lists to the touched ones (those with a message).
inline void addUnaryCandidates(const UnaryCosts& unary, MessageScratch& scratch, int& touchedCount)
{
    for (int c = 0; c < unary.count; ++c)
        if (!scratch.isTouched[unary.classes[c]]) {
            scratch.isTouched[unary.classes[c]] = true;
            scratch.touched[touchedCount++] = unary.classes[c];
        }
}

/// scratch.energy[c] for the touched classes: message * @a scale - unary cost. Clears the
/// accumulator for the next voxel.
inline void candidateEnergies(const UnaryCosts& unary, float scale, int touchedCount, UpdateScratch& scratch)
{
    for (int c = 0; c < touchedCount; ++c) {
        const uint8_t id = scratch.touched[c];
        float cost = unary.otherCost;
        for (int k = 0; k < unary.count; ++k)
            if (unary.classes[k] == id) cost = unary.costs[k];
        scratch.energy[c] = {static_cast<float>(scratch.message[id]) * scale - cost, id};
        scratch.message[id] = 0;
        scratch.isTouched[id] = false;
    }
}

/// Best first (ties: the lower id), the order in which Z is summed, the same for either kernel.
inline void sortCandidates(Candidate* energy, int count)
{
    const auto better = [](const Candidate& a, const Candidate& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); };
    if (count <= 8) { // usually 2-3 candidates: an insertion sort
        for (int c = 1; c < count; ++c)
            for (int j = c; j > 0 && better(energy[j], energy[j - 1]); --j) std::swap(energy[j], energy[j - 1]);
    } else {
        std::sort(energy, energy + count, better);
    }
}

/// The distribution of the sorted candidates, normalised by Z over every class of the table (the
/// unlisted ones sit at -otherCost): the best ones that are more probable than an unlisted class.
inline int64_t distributionOf(Candidate* energy, int count, float otherCost, int numClasses)
{
    const float best = count ? std::max(energy[0].first, -otherCost) : -otherCost;
    const float unlisted = expRelative(-otherCost - best);
    float sum = static_cast<float>(std::max(0, numClasses - count)) * unlisted;
    for (int c = 0; c < count; ++c) sum += (energy[c].first = expRelative(energy[c].first - best)); // now e^(E - best)
    ClassDistribution d;
    int slots = 0;
    for (int c = 0, top = std::min(count, ClassDistribution::kSlots); c < top; ++c) {
        if (!(energy[c].first > unlisted)) break; // no better than an unlisted class
        const int quanta = static_cast<int>(255.0f * energy[c].first / sum + 0.5f);
        if (quanta <= 0) break;
        d.classes[slots] = energy[c].second;
        d.quanta[slots++] = static_cast<uint8_t>(std::min(quanta, 255));
    }
    return d.pack();
}

} // namespace

int64_t VoxelUpdate::operator()(const VoxelStencil& stencil, const UnaryCosts& unary, UpdateScratch& scratch) const
{
    int touchedCount = 0;
    const int inBand = messages(stencil, scratch, touchedCount);
    addUnaryCandidates(unary, scratch, touchedCount);
    candidateEnergies(unary, messageUnit / static_cast<float>(std::max(inBand, 1)), touchedCount, scratch);
    sortCandidates(scratch.energy.data(), touchedCount);
    return distributionOf(scratch.energy.data(), touchedCount, unary.otherCost, numClasses);
}

} // namespace vdbpaint::internal
