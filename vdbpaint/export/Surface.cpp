#include "vdbpaint/export/Surface.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>
#include <openvdb/util/Util.h>
#include <tbb/parallel_for.h>

#include <cstring>
#include <fstream>

namespace vdbpaint {

namespace internal {

/// Sign for an unobserved voxel next to the band: that of the mean of its observed 6-neighbours.
float neighbourSign(const openvdb::tree::ValueAccessor<const openvdb::FloatTree>& acc, const openvdb::Coord& c)
{
    float sum = 0.0f;
    float value;
    for (const auto& n : openvdb::util::COORD_OFFSETS) {
        if (n.x() * n.x() + n.y() * n.y() + n.z() * n.z() != 1) continue;
        if (acc.probeValue(c + n, value)) sum += value;
    }
    return sum < 0.0f ? -1.0f : 1.0f;
}

} // namespace internal

openvdb::FloatGrid::Ptr redistancedSurface(const Scene& scene)
{
    const float trunc = static_cast<float>(scene.truncation());
    if (scene.sdf->activeVoxelCount() == 0) {
        auto empty = openvdb::FloatGrid::create(trunc);
        empty->setTransform(scene.transform()->copy());
        empty->setGridClass(openvdb::GRID_LEVEL_SET);
        empty->setName("surface");
        return empty;
    }
    openvdb::FloatGrid::Ptr work = scene.sdf->deepCopy();

    // The one-voxel shell around the observed voxels, signed like its observed neighbours, so the
    // fast-sweeping stencil sees no false interface at the back of the band.
    openvdb::MaskTree shell(scene.sdf->tree(), false, openvdb::TopologyCopy());
    openvdb::tools::dilateActiveValues(shell, 1, openvdb::tools::NN_FACE, openvdb::tools::IGNORE_TILES);
    shell.topologyDifference(scene.sdf->tree());
    work->tree().topologyUnion(shell);  // allocates the shell's leaves; shell voxels become active
    {
        openvdb::tree::LeafManager<openvdb::MaskTree> shellLeaves(shell);
        shellLeaves.foreach([&](const openvdb::MaskTree::LeafNodeType& leaf, size_t) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> observed(scene.sdf->tree());
            openvdb::tree::ValueAccessor<openvdb::FloatTree> out(work->tree());
            for (auto it = leaf.cbeginValueOn(); it; ++it) {
                const openvdb::Coord c = it.getCoord();
                out.setValueOff(c, internal::neighbourSign(observed, c) * trunc);
            }
        });
    }

    openvdb::FloatGrid::Ptr surface = openvdb::tools::sdfToSdf(*work, 0.0f, 1);
    if (!surface) throw InputError("re-distancing failed (no surface in the volume)");
    // Clamp to the band and restore a finite background for DCC tools.
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(surface->tree());
    leaves.foreach([trunc](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(openvdb::math::Clamp(*it, -trunc, trunc));
    });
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

TriangleMesh extractTriangleMesh(const Scene& scene)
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

    mesh.colors.resize(mesh.points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tools::GridSampler<openvdb::Vec3fGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(
            scene.color->getConstAccessor(), scene.color->transform());
        for (size_t i = r.begin(); i < r.end(); ++i) {
            const openvdb::Vec3f c = sampler.wsSample(openvdb::Vec3d(mesh.points[i]));
            for (int k = 0; k < 3; ++k)
                mesh.colors[i][k] = static_cast<uint8_t>(openvdb::math::Clamp(c[k] * 255.0f + 0.5f, 0.0f, 255.0f));
        }
    });
    return mesh;
}

void writePly(const std::filesystem::path& file, const TriangleMesh& mesh)
{
    const bool hasColor = mesh.colors.size() == mesh.points.size() && !mesh.points.empty();
    const bool hasLabel = mesh.labels.size() == mesh.points.size() && !mesh.points.empty();
    writeFileAtomically(file, [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\ncomment creator " << versionString() << "\n";
        out << "element vertex " << mesh.points.size() << "\n";
        out << "property float x\nproperty float y\nproperty float z\n";
        if (hasColor) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
        if (hasLabel) out << "property int label\nproperty float scalar_label\n";
        out << "element face " << mesh.triangles.size() << "\n";
        out << "property list uchar int vertex_indices\nend_header\n";
        std::vector<char> buf;
        const size_t vsize = 12 + (hasColor ? 3 : 0) + (hasLabel ? 8 : 0);
        buf.resize(vsize * mesh.points.size());
        char* p = buf.data();
        for (size_t i = 0; i < mesh.points.size(); ++i) {
            std::memcpy(p, mesh.points[i].asPointer(), 12);
            p += 12;
            if (hasColor) {
                std::memcpy(p, mesh.colors[i].data(), 3);
                p += 3;
            }
            if (hasLabel) {
                const int32_t l = mesh.labels[i];
                const float s = static_cast<float>(l);
                std::memcpy(p, &l, 4);
                std::memcpy(p + 4, &s, 4);
                p += 8;
            }
        }
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.resize(13 * mesh.triangles.size());
        p = buf.data();
        for (const auto& t : mesh.triangles) {
            *p++ = 3;
            const int32_t idx[3] = {static_cast<int32_t>(t[0]), static_cast<int32_t>(t[1]), static_cast<int32_t>(t[2])};
            std::memcpy(p, idx, 12);
            p += 12;
        }
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    });
}

} // namespace vdbpaint
