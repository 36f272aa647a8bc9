#include "vdbpaint/export/ClassMeshes.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/export/Surface.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <map>
#include <set>

namespace vdbpaint {

namespace internal {

/// The label of a triangle: the majority of its vertices', else the smallest one other than 0.
int32_t triangleLabel(const TriangleMesh& mesh, const openvdb::Vec3I& t)
{
    const int32_t a = mesh.labels[t[0]], b = mesh.labels[t[1]], c = mesh.labels[t[2]];
    if (a == b || a == c) return a;
    if (b == c) return b;
    int32_t best = 0;
    for (int32_t label : {a, b, c})
        if (label != 0 && (best == 0 || label < best)) best = label;
    return best;
}

/// The triangles @a triangles of @a mesh with the vertices they use, every vertex labelled
/// @a label. @a remap (one entry per vertex of @a mesh, all unused) is left as it was found.
TriangleMesh subMesh(const TriangleMesh& mesh, const std::vector<uint32_t>& triangles, int32_t label,
                     std::vector<uint32_t>& remap)
{
    constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
    TriangleMesh out;
    std::vector<uint32_t> used;
    out.triangles.reserve(triangles.size());
    for (uint32_t t : triangles) {
        openvdb::Vec3I triangle;
        for (int k = 0; k < 3; ++k) {
            uint32_t& index = remap[mesh.triangles[t][k]];
            if (index == kUnused) {
                index = static_cast<uint32_t>(used.size());
                used.push_back(mesh.triangles[t][k]);
            }
            triangle[k] = index;
        }
        out.triangles.push_back(triangle);
    }
    for (uint32_t v : used) {
        out.points.push_back(mesh.points[v]);
        if (!mesh.colors.empty()) out.colors.push_back(mesh.colors[v]);
        remap[v] = kUnused;
    }
    out.labels.assign(used.size(), label);
    return out;
}

/// A file name for @a label's mesh that no name in @a taken (lower case) has; adds it there.
std::string classFileName(int32_t label, const ClassTable& classes, std::set<std::string>& taken)
{
    std::string name = "unlabelled";
    if (label != 0) {
        const ClassInfo* info = classes.find(label);
        name = info ? info->name : "class_" + std::to_string(label);
    }
    for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
    if (name[0] == '.') name[0] = '_';
    const auto lower = [](std::string s) {
        std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        return s;
    };
    while (taken.count(lower(name))) name += "_" + std::to_string(label);
    taken.insert(lower(name));
    return name + ".ply";
}

} // namespace internal

std::vector<ClassMesh> splitMeshByClass(const TriangleMesh& mesh, const ClassTable& classes)
{
    if (mesh.triangles.empty()) return {};
    if (mesh.labels.size() != mesh.points.size())
        throw InputError("the mesh has no vertex labels to split it by (run label or predict first)");
    std::map<int32_t, std::vector<uint32_t>> byLabel;
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
        byLabel[internal::triangleLabel(mesh, mesh.triangles[t])].push_back(static_cast<uint32_t>(t));
    std::vector<uint32_t> remap(mesh.points.size(), std::numeric_limits<uint32_t>::max());
    std::set<std::string> taken;
    std::vector<ClassMesh> parts;
    for (const auto& [label, triangles] : byLabel)
        parts.push_back({label, internal::classFileName(label, classes, taken), internal::subMesh(mesh, triangles, label, remap)});
    return parts;
}

std::vector<ClassMesh> exportClassMeshes(const Scene& scene, const std::filesystem::path& dir,
                                         const ClassMeshOptions& options)
{
    prepareOutputFolder(dir);
    if (!scene.label) throw InputError("the scene has no label grid to split the mesh by (run label or predict first)");
    std::vector<ClassMesh> parts = splitMeshByClass(extractTriangleMesh(scene, !options.colorByLabel), scene.classes);
    for (ClassMesh& part : parts) {
        if (options.colorByLabel) part.mesh.colors.assign(part.mesh.points.size(), scene.classes.colorOf(part.label));
        writePly(dir / part.fileName, part.mesh, options.creator);
    }
    return parts;
}

} // namespace vdbpaint
