#include "vdbpaint/export/Surface.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Palette.h"

#include <fmt/format.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>
#include <openvdb/util/Util.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>

namespace vdbpaint {

openvdb::FloatGrid::Ptr redistancedSurface(const Scene& scene)
{
    const float trunc = static_cast<float>(scene.truncation());
    const float bandVoxels = trunc / static_cast<float>(scene.voxelSize());
    const TriangleMesh mesh = extractTriangleMesh(scene, false);
    openvdb::FloatGrid::Ptr surface;
    if (mesh.triangles.empty()) {
        surface = openvdb::FloatGrid::create(trunc);
    } else {
        // Exact Euclidean distance to the fused zero crossing (meshToVolume wants index space)...
        const openvdb::math::Transform& xform = *scene.transform();
        std::vector<openvdb::Vec3s> indexPoints(mesh.points.size());
        for (size_t i = 0; i < mesh.points.size(); ++i)
            indexPoints[i] = openvdb::Vec3s(xform.worldToIndex(openvdb::Vec3d(mesh.points[i])));
        const openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> indexMesh(indexPoints, mesh.triangles);
        surface = openvdb::tools::meshToVolume<openvdb::FloatGrid>(indexMesh, xform, bandVoxels, bandVoxels,
                                                                   openvdb::tools::UNSIGNED_DISTANCE_FIELD);
        // ...signed like the fused distance. Voxels the cameras never saw have no sign: they are
        // made inactive and take their sign from the signed flood fill below.
        openvdb::tree::LeafManager<openvdb::FloatTree> leaves(surface->tree());
        leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> fused(scene.sdf->tree());
            for (auto it = leaf.beginValueOn(); it; ++it) {
                float value;
                if (!fused.probeValue(it.getCoord(), value)) {
                    it.setValueOff();
                    continue;
                }
                const float d = std::min(*it, trunc);
                it.setValue(value < 0.0f ? -d : d);
            }
        });
    }
    openvdb::tools::changeLevelSetBackground(surface->tree(), trunc);
    openvdb::tools::signedFloodFill(surface->tree());
    surface->setTransform(scene.transform()->copy());
    surface->setGridClass(openvdb::GRID_LEVEL_SET);
    surface->setName("surface");
    return surface;
}

openvdb::BoolGrid::Ptr meshableCells(const Scene& scene)
{
    auto mask = openvdb::BoolGrid::create(false);
    mask->tree().topologyUnion(scene.sdf->tree());
    openvdb::tools::erodeActiveValues(mask->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                      openvdb::tools::IGNORE_TILES);
    mask->setTransform(scene.transform()->copy());
    return mask;
}

TriangleMesh extractTriangleMesh(const Scene& scene, bool withColor)
{
    TriangleMesh mesh;
    if (scene.sdf->activeVoxelCount() == 0) return mesh;
    openvdb::tools::VolumeToMesh mesher(0.0, 0.0);
    mesher.setSurfaceMask(meshableCells(scene));
    mesher(*scene.sdf);

    mesh.points.assign(mesher.pointList().get(), mesher.pointList().get() + mesher.pointListSize());
    openvdb::tools::PolygonPoolList& pools = mesher.polygonPoolList();
    for (size_t n = 0; n < mesher.polygonPoolListSize(); ++n) {
        const openvdb::tools::PolygonPool& pool = pools[n];
        // OpenVDB winds its polygons clockwise seen from outside (Houdini's convention); PLY
        // readers expect counter-clockwise, hence the reversed order.
        for (size_t i = 0; i < pool.numQuads(); ++i) {
            const openvdb::Vec4I& q = pool.quad(i);
            mesh.triangles.emplace_back(q[0], q[2], q[1]);
            mesh.triangles.emplace_back(q[0], q[3], q[2]);
        }
        for (size_t i = 0; i < pool.numTriangles(); ++i) {
            const openvdb::Vec3I& t = pool.triangle(i);
            mesh.triangles.emplace_back(t[0], t[2], t[1]);
        }
    }

    if (scene.label) {
        // The label of the nearest voxel; where that one has none, the most common label among
        // the 8 voxels around the vertex (a vertex lies between voxels on both sides of the
        // surface, and only some of them may carry labels).
        mesh.labels.resize(mesh.points.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
            const openvdb::Int32Grid::ConstAccessor acc = scene.label->getConstAccessor();
            const openvdb::math::Transform& xform = scene.label->transform();
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const openvdb::Vec3d ijk = xform.worldToIndex(openvdb::Vec3d(mesh.points[i]));
                int32_t label = acc.getValue(openvdb::Coord::round(ijk));
                if (label == 0) {
                    const openvdb::Coord base = openvdb::Coord::floor(ijk);
                    std::array<int32_t, 8> around{};
                    for (int c = 0; c < 8; ++c) around[c] = acc.getValue(base.offsetBy(c >> 2, (c >> 1) & 1, c & 1));
                    int best = 0;
                    for (int32_t candidate : around) {
                        const int n = static_cast<int>(std::count(around.begin(), around.end(), candidate));
                        if (candidate != 0 && n > best) {
                            best = n;
                            label = candidate;
                        }
                    }
                }
                mesh.labels[i] = label;
            }
        });
    }

    if (!withColor) return mesh;
    mesh.colors.resize(mesh.points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        // GridSampler keeps a reference to its accessor: the accessor must outlive it.
        const openvdb::Vec3fGrid::ConstAccessor colorAcc = scene.color->getConstAccessor();
        openvdb::tools::GridSampler<openvdb::Vec3fGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(
            colorAcc, scene.color->transform());
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const openvdb::Vec3f c = sampler.wsSample(openvdb::Vec3d(mesh.points[i]));
            for (int k = 0; k < 3; ++k)
                mesh.colors[i][k] = static_cast<uint8_t>(openvdb::math::Clamp(c[k] * 255.0f + 0.5f, 0.0f, 255.0f));
        }
    });
    return mesh;
}

void colorVerticesByLabel(TriangleMesh& mesh, const ClassTable& classes)
{
    if (mesh.labels.size() != mesh.points.size() || mesh.points.empty())
        throw InputError("the scene has no label grid to colour the mesh by (run label or predict first)");
    mesh.colors.resize(mesh.points.size());
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        const ClassInfo* info = classes.find(mesh.labels[i]);
        mesh.colors[i] = info ? info->color : defaultClassColor(mesh.labels[i]);
    }
}

} // namespace vdbpaint
