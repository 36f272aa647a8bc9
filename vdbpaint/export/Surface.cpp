#include "vdbpaint/export/Surface.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/ZeroCrossing.h"

#include <fmt/format.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace vdbpaint {

namespace internal {

/// The distance of voxel @a ijk (fused distance @a value) to the fused zero crossing, signed like
/// @a value, or NaN when no observed face neighbour has the other sign. Newton steps onto the
/// crossing of the trilinear interpolation give it (scene/ZeroCrossing.h), at most the distance to
/// the nearest edge crossing; where they fail, the distance to the plane through the edge
/// crossings (FastSweeping's InitSdf formula). Unobserved neighbours make no crossing.
float distanceToCrossing(const openvdb::FloatGrid::ConstAccessor& fused, const openvdb::Coord& ijk, float value,
                         float voxelSize)
{
    float sum = 0.0f, nearest = 1.0f;  // in voxels
    bool crossed = false;
    for (int axis = 0; axis < 3; ++axis) {
        float t = 1.0f;
        bool crossedHere = false;
        for (int side = 0; side < 2; ++side) {
            openvdb::Coord n = ijk;
            n[axis] += side ? 1 : -1;
            float neighbour;
            if (!fused.probeValue(n, neighbour) || (neighbour < 0.0f) == (value < 0.0f)) continue;
            t = std::min(t, value / (value - neighbour));
            crossedHere = true;
        }
        if (!crossedHere) continue;
        if (t <= 0.0f) return 0.0f;  // the voxel is on the crossing
        crossed = true;
        sum += 1.0f / (t * t);
        nearest = std::min(nearest, t);
    }
    if (!crossed) return std::numeric_limits<float>::quiet_NaN();
    float d = 1.0f / std::sqrt(sum);
    if (const std::optional<openvdb::Vec3d> q = ontoZeroCrossing(fused, ijk.asVec3d()))
        d = std::min(static_cast<float>((*q - ijk.asVec3d()).length()), nearest);
    return value < 0.0f ? -d * voxelSize : d * voxelSize;
}

/// The fixed values of the sweep: a copy of @a sdf whose observed voxels next to a crossing hold
/// distanceToCrossing() (active); the other observed voxels are inactive, +-@a trunc with the fused sign.
openvdb::FloatGrid::Ptr sweepBoundary(const openvdb::FloatGrid& sdf, float trunc)
{
    openvdb::FloatGrid::Ptr boundary = sdf.deepCopy();
    const float voxelSize = static_cast<float>(sdf.voxelSize()[0]);
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(boundary->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        const openvdb::FloatGrid::ConstAccessor fused = sdf.getConstAccessor();
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const float d = distanceToCrossing(fused, it.getCoord(), *it, voxelSize);
            if (std::isnan(d)) {
                it.setValue(*it < 0.0f ? -trunc : trunc);
                it.setValueOff();
            } else {
                it.setValue(d);
            }
        }
    });
    return boundary;
}

/// Fast sweeping from sweepBoundary() over the observed voxels (the active voxels of @a sdf), clamped
/// to +-@a trunc; null when no two observed neighbours differ in sign.
openvdb::FloatGrid::Ptr sweptDistances(const openvdb::FloatGrid& sdf, float trunc)
{
    auto observed = openvdb::BoolGrid::create(false);
    observed->tree().topologyUnion(sdf.tree());
    observed->setTransform(sdf.transform().copy());
    openvdb::tools::FastSweeping<openvdb::FloatGrid> sweeping;
    if (!sweeping.initMask(*sweepBoundary(sdf, trunc), *observed) || sweeping.boundaryVoxelCount() == 0) return nullptr;
    if (sweeping.sweepingVoxelCount() > 0) sweeping.sweep();
    openvdb::FloatGrid::Ptr distances = sweeping.sdfGrid();
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(distances->tree());
    leaves.foreach([trunc](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(openvdb::math::Clamp(*it, -trunc, trunc));
    });
    return distances;
}

} // namespace internal

openvdb::FloatGrid::Ptr redistancedSurface(const Scene& scene)
{
    const float trunc = static_cast<float>(scene.truncation());
    openvdb::FloatGrid::Ptr surface = internal::sweptDistances(*scene.sdf, trunc);
    if (!surface) surface = openvdb::FloatGrid::create(trunc);
    // Voxels the cameras never saw are inactive and take their sign from the signed flood fill.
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
    for (size_t i = 0; i < mesh.points.size(); ++i) mesh.colors[i] = classes.colorOf(mesh.labels[i]);
}

} // namespace vdbpaint
