#pragma once
/// @file ClassMeshes.h
/// @brief One mesh per class of a labelled scene, so that a DCC scene can place, hide or shade
/// each object on its own.
///
/// @code
/// exportClassMeshes(scene, "meshes");   // meshes/chair.ply, meshes/table.ply, meshes/unlabelled.ply
/// @endcode
///
/// The labelled mesh of extractTriangleMesh() (Surface.h) is split by triangle: a triangle goes to
/// the label that at least two of its vertices carry, and one whose three vertices all differ to
/// the smallest of its labels other than 0. Majority rather than "all three equal": that would
/// drop every triangle along a class border, leaving a gap between touching objects (a chair on
/// the floor), while majority splits the mesh into pieces whose union is the whole mesh. Each
/// piece keeps the vertices it uses, with their fused colour or its class's colour; its vertex
/// labels are all its class's.
///
/// File names: the class name with every character but letters, digits, '-', '_' and '.'
/// replaced by '_' (and a leading '.' too), "class_<id>" for a class missing from the table,
/// "unlabelled" for label 0; a name already given (ignoring case) gets "_<id>" appended.

#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/scene/Scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace vdbpaint {

/// The triangles of one label, with the vertices they use.
struct ClassMesh {
    int32_t label = 0;
    std::string fileName; ///< e.g. "chair.ply"
    TriangleMesh mesh;
};

/// Splits @a mesh by the labels of its triangles' vertices, in ascending label order; labels
/// without triangles are left out. @throw InputError when the mesh has triangles but no labels.
std::vector<ClassMesh> splitMeshByClass(const TriangleMesh& mesh, const ClassTable& classes);

struct ClassMeshOptions {
    bool colorByLabel = false; ///< vertex colours: the classes' display colours instead of the fused colour
    std::string creator;       ///< PLY comment
};

/// Writes splitMeshByClass() of the scene's mesh into @a dir, one binary PLY a class (io/PlyFile.h,
/// each atomically); @a dir is created when missing. Files of other names in @a dir are left.
/// @throw InputError naming @a dir when it is a file or cannot be created, when the scene has no
/// label grid, or naming a file that cannot be written.
std::vector<ClassMesh> exportClassMeshes(const Scene& scene, const std::filesystem::path& dir,
                                         const ClassMeshOptions& options = {});

} // namespace vdbpaint
