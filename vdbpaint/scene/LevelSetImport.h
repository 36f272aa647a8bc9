#pragma once
/// @file LevelSetImport.h
/// @brief A VDB written by Houdini, Blender or OpenVDB's own tools as a vdbpaint scene.
///
/// Its level set (a narrow-band signed distance FloatGrid, negative inside) becomes the scene's
/// "sdf", its active voxels the observed ones (weight 1) and its background the truncation; its
/// colour grid ("Cd", Houdini's name, or "color") is sampled onto the sdf's voxels as "color".
/// The transform is kept: any translation (a cell-centred half-voxel offset included) is honoured
/// by every operator, so the volume can be painted, labelled and exported back in place.
///
/// @code
/// Scene scene = importLevelSet("bunny.vdb");           // the one level set, or "surface" / "sdf"
/// Scene named = importLevelSet("shot.vdb", {"collision"});
/// @endcode

#include "vdbpaint/scene/Scene.h"

#include <filesystem>
#include <string>

namespace vdbpaint {

struct LevelSetImportParams {
    /// The level set's grid name; empty: the file's one grid of class level set, else a float
    /// grid named "surface" or "sdf".
    std::string grid;
};

/// Which grids of the file an import used.
struct LevelSetSource {
    std::string grid;      ///< the level set's name in the file
    std::string colorGrid; ///< the colour grid's name; empty: none
};

/// @a source, when given, receives the names of the grids used.
/// @throw InputError naming @a file (and the grid) when it cannot be read, holds no level set
/// (the grids it has are listed), the chosen grid is a fog volume or not a valid float narrow-band
/// level set (openvdb::tools::checkLevelSet), its transform is one vdbpaint cannot honour
/// (rotated, sheared, non-uniform, mirrored, frustum), or its colour grid is not Vec3f.
Scene importLevelSet(const std::filesystem::path& file, const LevelSetImportParams& params = {},
                     LevelSetSource* source = nullptr);

} // namespace vdbpaint
