#pragma once
/// @file LabelSource.h
/// @brief Provenance of the labels: the scene's "label_source" grid (Int32) says, for each voxel
/// of "label", what set its label: the user's paint, mean-field spreading the user's labels, or
/// the forest's prediction.
///
/// The rule, per voxel of "label" (docs/formats.md#label-provenance):
/// - label 0: None;
/// - label == user_label (and not 0): Painted (the solver clamps painted voxels to their class);
/// - otherwise the source of the operation that last changed the label: Propagated for mean-field
///   over the user labels (`label`, the viewer's annotate and train modes), Forest for a solve with
///   the forest's unaries (`predict`, `batch`, the viewer's predict mode once a prediction has
///   arrived). A label an operation left as it was keeps its earlier Propagated or Forest source.
/// A volume saved before label_source existed gets Forest where it has a forest_label grid (it was
/// predicted) and Propagated otherwise (legacyOrigin).
///
/// @code
/// LabelSourceTracker provenance(scene);   // before the operation
/// ... solver.writeLabels();               // it changes scene.label
/// provenance.update(scene, LabelSource::Propagated);
/// @endcode

#include "vdbpaint/scene/Scene.h"

#include <array>
#include <cstdint>
#include <string>

namespace vdbpaint {

enum class LabelSource : int32_t { None = 0, Painted = 1, Propagated = 2, Forest = 3 };
constexpr int kLabelSourceCount = 4;

/// "none", "painted", "propagated", "forest".
const char* labelSourceName(LabelSource source);
/// The display colour of @a source (RGB 0-255), for the viewer's provenance view and its legend.
std::array<uint8_t, 3> labelSourceColour(LabelSource source);

/// The rule above for one voxel: its @a label and @a user label now, its label @a before the
/// operation and the @a previous source, and the operation's @a origin (Propagated or Forest).
LabelSource labelSourceOf(int32_t label, int32_t user, int32_t before, LabelSource previous, LabelSource origin);

/// The origin of the labels of a scene without a label_source grid: Forest when it has a
/// forest_label grid, else Propagated.
LabelSource legacyOrigin(const Scene& scene);
/// Derives scene.labelSource by the rule when the scene has labels and no label_source (a volume
/// from before it existed, or from another tool); leaves it as it is otherwise.
void ensureLabelSource(Scene& scene);

/// The labels and their sources before an operation; update() sets scene.labelSource after it.
class LabelSourceTracker {
public:
    /// Copies scene.label and scene.labelSource (derived by legacyOrigin when missing).
    explicit LabelSourceTracker(const Scene& scene);
    /// scene.labelSource := the rule over scene.label now (its active voxels), with the labels and
    /// sources taken before and @a origin for the labels that changed; then takes them again, so
    /// that the next update sees only later changes. Leaf by leaf, in parallel.
    void update(Scene& scene, LabelSource origin);

private:
    openvdb::Int32Grid::ConstPtr mLabel, mSource; ///< null when the scene had none
};

/// Voxels per source among the active voxels of a label_source grid; @c invalid counts values
/// outside 0-3.
struct LabelSourceCounts {
    std::array<uint64_t, kLabelSourceCount> voxels{};
    uint64_t invalid = 0;
    uint64_t of(LabelSource s) const { return voxels[size_t(s)]; }
};
LabelSourceCounts countLabelSources(const openvdb::Int32Grid& grid);
/// "painted 1234, propagated 5678, forest 0, none 12" (", 3 invalid" when there are such values).
std::string describeLabelSources(const LabelSourceCounts& counts);

} // namespace vdbpaint
