#pragma once
/// @file Scene.h
/// @brief The Scene owns every OpenVDB grid of a volume over one transform; save/load = one .vdb.
///
/// Grids (names as stored in the file):
/// - "sdf"    FloatGrid, level-set class: truncated signed distance in metres, positive in front of
///            the surface, background = +truncation. Active voxels = observed voxels (weight > 0).
/// - "weight" FloatGrid: accumulated fusion weight (unitless, capped), background 0.
/// - "color"  Vec3fGrid: RGB in 0..1, background 0.
/// The three share one topology; operators work leaf by leaf over "sdf" and probe the others.
/// - "label", "user_label", "gt_label", "gt_instance", "forest_label", "segment", "label_source"
///   Int32Grid and "label_q" Int64Grid: see below.
/// File metadata: "creator" = "vdbpaint <version>", "vdbpaint_voxel_size", "vdbpaint_truncation",
/// "vdbpaint_classes" (ClassTable::toText()).

#include "vdbpaint/scene/ClassTable.h"

#include <openvdb/openvdb.h>

#include <filesystem>
#include <string>

namespace vdbpaint {

/// Voxel sizes a Scene accepts, metres: below 0.1 mm OpenVDB's transforms lose precision (and no
/// depth sensor resolves it); above 1 m there is no scene left to label.
constexpr double kMinVoxelSize = 1e-4;
constexpr double kMaxVoxelSize = 1.0;

class Scene {
public:
    /// @param voxelSize  voxel edge length, metres
    /// @param truncation truncation distance of the signed distance, metres
    Scene(double voxelSize, double truncation);

    double voxelSize() const { return mVoxelSize; }
    double truncation() const { return mTruncation; }
    const openvdb::math::Transform::Ptr& transform() const { return mTransform; }
    /// World position, metres, of voxel (0, 0, 0)'s centre: world = indexOrigin() + voxelSize() * ijk.
    /// 0 for the scenes vdbpaint creates; a volume from another tool (or ours moved in Houdini)
    /// may carry any translation, a half-voxel offset of cell-centred grids included.
    openvdb::Vec3d indexOrigin() const { return mTransform->indexToWorld(openvdb::Vec3d(0.0)); }

    openvdb::FloatGrid::Ptr sdf;
    openvdb::FloatGrid::Ptr weight;
    openvdb::Vec3fGrid::Ptr color;
    /// Label grids (Int32, class ids, 0 = unlabeled, background 0); each is null until it exists.
    openvdb::Int32Grid::Ptr label;      ///< "label": the MPM labels of the mean-field solver (eq. 13)
    openvdb::Int32Grid::Ptr userLabel;  ///< "user_label": what the user painted (eq. 6 unaries)
    openvdb::Int32Grid::Ptr gtLabel;    ///< "gt_label": ground truth from an imported scan (evaluation only)
    openvdb::Int32Grid::Ptr gtInstance; ///< "gt_instance": ground-truth instance ids (evaluation only)
    openvdb::Int32Grid::Ptr forestLabel;///< "forest_label": the forest's most probable class (eq. 9 before mean-field)
    openvdb::Int32Grid::Ptr segment;    ///< "segment": surface segment ids, 1.. (segment/SurfaceSegmentation.h); 0 = none
    /// "label_source": what set each voxel's label, on label's active voxels: 0 none, 1 painted,
    /// 2 propagated, 3 forest (scene/LabelSource.h keeps it up to date).
    openvdb::Int32Grid::Ptr labelSource;
    /// "label_q": the mean-field marginals Q, kept between calls (see scene/ClassDistribution.h for
    /// the packing: the top 4 classes of each voxel with 8-bit probabilities in one int64).
    openvdb::Int64Grid::Ptr labelQ;
    /// The classes, stored as "vdbpaint_classes" file metadata.
    ClassTable classes;

    /// A new, empty Int32 label grid named @a name on this scene's transform (background 0).
    openvdb::Int32Grid::Ptr createLabelGrid(const std::string& name) const;

    /// Number of observed voxels.
    openvdb::Index64 activeVoxelCount() const { return sdf->activeVoxelCount(); }
    /// Bytes held by all grids.
    openvdb::Index64 memoryBytes() const;

    /// Writes all grids and metadata to @a file (Blosc-compressed), through a temporary file that
    /// is renamed at the end, so an interrupted save leaves an older file intact.
    void save(const std::filesystem::path& file) const;
    /// @throw InputError naming the file when it is missing, not a VDB, damaged, or not a
    /// vdbpaint scene (no "sdf" grid).
    static Scene load(const std::filesystem::path& file);
    /// The scene of @a grids and file metadata @a meta, which volumeProblems() (VolumeCheck.h)
    /// found no fault in: how load() and the VDB importers make one. @a source names them in errors.
    static Scene fromCheckedGrids(const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta, const std::string& source);

private:
    double mVoxelSize, mTruncation;
    openvdb::math::Transform::Ptr mTransform;
};

/// Calls openvdb::initialize() once.
void initializeOpenVdb();

/// The version string written as file metadata.
const char* versionString();

/// Writes @a grids to @a file through "<file>.tmp-<pid>" + rename. @a compression is one of
/// "blosc", "zip", "none". @throw InputError naming the file on failure.
void writeVdbAtomically(const std::filesystem::path& file, const openvdb::GridPtrVec& grids,
                        const openvdb::MetaMap& meta, const std::string& compression = "blosc");

/// Reads every grid of @a file. @throw InputError naming the file when it is missing, not a VDB
/// or damaged.
openvdb::GridPtrVecPtr readVdb(const std::filesystem::path& file, openvdb::MetaMap::Ptr* meta = nullptr);

} // namespace vdbpaint
