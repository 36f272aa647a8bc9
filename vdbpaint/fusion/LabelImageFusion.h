#pragma once
/// @file LabelImageFusion.h
/// @brief Ground truth for a fused scene: a sequence's per-pixel class and instance images voted
/// into the scene's "gt_label" and "gt_instance" grids.
///
/// @code
/// LabelImageFusion labels(scene);
/// fuseSequence(*sequence, range, integrator, strict, {}, [&](const RgbdFrame& f) { labels.addFrame(f); });
/// labels.writeTo(scene);
/// @endcode
///
/// Beside each depth image frame-NNNNNN.depth.{png,exr} (the 7-Scenes layout, as `vdbpaint
/// sample` writes it) lie frame-NNNNNN.label.png (class ids) and frame-NNNNNN.instance.png
/// (instance ids), 0 = no surface. Every pixel with a valid depth and an id > 0 is back-projected
/// and votes for the voxel holding it; each observed voxel keeps its most voted id (LabelVotes.h).

#include "vdbpaint/io/RgbdFrame.h"
#include "vdbpaint/scene/LabelVotes.h"
#include "vdbpaint/scene/Scene.h"

#include <filesystem>
#include <vector>

namespace vdbpaint {

/// The class and instance images beside a depth image.
struct LabelImagePaths {
    std::filesystem::path classes, instances;
};

/// Paths of the label images of the frame whose depth image is @a depthFile.
/// @throw FrameError naming @a depthFile when it is not named frame-NNNNNN.depth.<ext>.
LabelImagePaths labelImagesBeside(const std::filesystem::path& depthFile);

class LabelImageFusion {
public:
    /// Votes are cast into @a scene's voxels (its transform); the scene itself is not changed.
    explicit LabelImageFusion(const Scene& scene);

    /// Adds the votes of @a frame's label images (frame.name is its depth file).
    /// @throw FrameError naming the file when a label image is missing, damaged or of another
    ///        size than the depth image.
    void addFrame(const RgbdFrame& frame);

    /// Sets @a scene.gtLabel and @a scene.gtInstance to the majority ids of the voxels that are
    /// observed (active in scene.sdf) and have votes.
    void writeTo(Scene& scene);

    /// Number of votes so far (pixels with depth and a class id > 0).
    size_t voteCount() const { return mClassVotes.size(); }

private:
    openvdb::math::Transform::Ptr mTransform;
    std::vector<LabelVote> mClassVotes, mInstanceVotes;
};

} // namespace vdbpaint
