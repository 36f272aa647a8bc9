#pragma once
/// @file TrainingSampler.h
/// @brief Class-balanced training voxels for the forest (paper section 6.1: "equal numbers per
/// class, 1000 each") drawn from a label grid, each with its current label.
///
/// @code
/// TrainingSampler sampler(*scene.label, {1000, seed});
/// for (int epoch = 0; epoch < epochs; ++epoch) {
///     const LabelledVoxels draw = sampler.draw();   // up to 1000 voxels of every class present
///     features.compute(draw.voxels, rows);          // then forest.update(...)
/// }
/// @endcode
///
/// The labelled voxels (active, label > 0) are collected once, by class, in tree order. Each draw
/// takes min(perClass, n_c) distinct voxels of every class c uniformly (a partial Fisher-Yates
/// shuffle with one std::mt19937_64 seeded from the seed), so successive draws are independent
/// samples of the same labelling: a stream in which every class is equally frequent however
/// unequal the classes' sizes. Deterministic for a given seed.

#include <openvdb/openvdb.h>

#include <cstdint>
#include <random>
#include <vector>

namespace vdbpaint {

struct LabelledVoxels {
    std::vector<openvdb::Coord> voxels; ///< index coordinates
    std::vector<uint8_t> labels;        ///< their class ids (1..255)
    size_t size() const { return voxels.size(); }
};

struct TrainingSamplerParams {
    int perClass = 1000; ///< voxels drawn per class and draw (the paper: 1000), >= 1
    uint64_t seed = 1;
};

class TrainingSampler {
public:
    /// Collects the labelled voxels of @a labels (values > 0, ids above 255 are errors).
    /// @throw InputError when a label is outside 0..255.
    TrainingSampler(const openvdb::Int32Grid& labels, const TrainingSamplerParams& params);

    /// A fresh class-balanced draw.
    LabelledVoxels draw();

    /// Number of labelled voxels per class id (index = id), the candidates of every draw.
    std::vector<size_t> classSizes() const;
    /// Classes with at least one labelled voxel.
    int classCount() const;

private:
    TrainingSamplerParams mParams;
    std::vector<std::vector<openvdb::Coord>> mByClass; ///< index = class id
    std::mt19937_64 mRng;
};

} // namespace vdbpaint
