#pragma once
/// @file DccExport.h
/// @brief A .vdb for Houdini and Blender: only grid types OpenVDB registers, standard names.
///
/// Grids written:
/// - "surface" FloatGrid, level-set class: re-distanced signed distance (metres, negative inside),
///   background = truncation, after signed flood fill (see Surface.h).
/// - "density" FloatGrid, fog-volume class: 0 outside, ramping to 1 one truncation inside the
///   surface, empty beyond (a shell: a scan's flood-filled inside is unbounded).
/// - "color"   Vec3fGrid: RGB 0..1 on the observed voxels.
/// - "label"   Int32Grid: class id per observed voxel, 0 = unlabeled (all 0 until labels exist).
/// - "label_source" Int32Grid: what set each observed voxel's label (scene/LabelSource.h: 0 none,
///   1 painted, 2 propagated, 3 forest), all 0 until labels exist.
/// - "label_color" Vec3SGrid: the class's display colour (ClassTable::colorOf, RGB 0..1) on each
///   voxel with a label other than 0; the others inactive, background 0. For DCC shading: "label"
///   must be read nearest-neighbour, while colours may be interpolated.
/// - "prob_<class>" FloatGrid, fog-volume class, saved as half float: only when the scene has
///   mean-field marginals ("label_q"), one per class other than 0 that Q lists anywhere; the
///   class's probability in Q (quantised to 1/255), active where > 0, background 0. <class> is
///   the name in the class table, or the id for a class missing from it.
/// File metadata: "creator" = "vdbpaint <version>", "vdbpaint_classes" (the class table as text,
/// one "id name r g b" per line).

#include "vdbpaint/scene/Scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace vdbpaint {

struct DccExportOptions {
    std::string compression = "blosc"; ///< blosc | zip | none
};

/// Builds the DCC grids of @a scene (surface, density, color, label, label_source, label_color,
/// then prob_* by class id).
openvdb::GridPtrVec dccGrids(const Scene& scene);

/// Writes dccGrids() to @a file atomically and returns the names of the grids written, in order.
/// @throw InputError naming the file on failure.
std::vector<std::string> exportDccVdb(const Scene& scene, const std::filesystem::path& file,
                                      const DccExportOptions& options = {});

} // namespace vdbpaint
