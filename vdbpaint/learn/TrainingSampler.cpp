#include "vdbpaint/learn/TrainingSampler.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <algorithm>

namespace vdbpaint {

TrainingSampler::TrainingSampler(const openvdb::Int32Grid& labels, const TrainingSamplerParams& params)
    : mParams(params), mByClass(256), mRng(params.seed)
{
    if (params.perClass < 1) throw InputError(fmt::format("training samples per class must be >= 1 (got {})", params.perClass));
    for (auto it = labels.cbeginValueOn(); it; ++it) {
        const int id = *it;
        if (id <= 0) continue;
        if (id > 255) {
            const openvdb::Coord c = it.getCoord();
            throw InputError(fmt::format("grid '{}': label {} at ({}, {}, {}) is outside the class ids 0..255", labels.getName(), id, c.x(), c.y(), c.z()));
        }
        mByClass[size_t(id)].push_back(it.getCoord());
    }
}

LabelledVoxels TrainingSampler::draw()
{
    LabelledVoxels out;
    for (size_t id = 1; id < mByClass.size(); ++id) {
        std::vector<openvdb::Coord>& pool = mByClass[id];
        const size_t take = std::min(pool.size(), size_t(mParams.perClass));
        // Partial Fisher-Yates: the first `take` entries become a uniform sample without replacement.
        for (size_t i = 0; i < take; ++i) {
            std::uniform_int_distribution<size_t> pick(i, pool.size() - 1);
            std::swap(pool[i], pool[pick(mRng)]);
            out.voxels.push_back(pool[i]);
            out.labels.push_back(static_cast<uint8_t>(id));
        }
    }
    return out;
}

std::vector<size_t> TrainingSampler::classSizes() const
{
    std::vector<size_t> sizes;
    for (const auto& pool : mByClass) sizes.push_back(pool.size());
    return sizes;
}

int TrainingSampler::classCount() const
{
    return static_cast<int>(std::count_if(mByClass.begin(), mByClass.end(), [](const auto& pool) { return !pool.empty(); }));
}

} // namespace vdbpaint
