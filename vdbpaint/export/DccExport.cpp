#include "vdbpaint/export/DccExport.h"

#include "vdbpaint/export/Surface.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

namespace vdbpaint {

openvdb::GridPtrVec dccGrids(const Scene& scene)
{
    openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);

    // A scan is an open surface, so its flood-filled "inside" is unbounded; sdfToFogVolume would
    // fill it with dense tiles. The fog is instead the inner half of the band: 0 at the surface,
    // ramping to 1 one truncation inside, and empty beyond.
    const float trunc = static_cast<float>(scene.truncation());
    openvdb::FloatGrid::Ptr density = openvdb::FloatGrid::create(0.0f);
    density->setTransform(scene.transform()->copy());
    density->tree().topologyUnion(surface->tree());
    density->tree().voxelizeActiveTiles();
    {
        openvdb::tree::LeafManager<openvdb::FloatTree> leaves(density->tree());
        leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
            openvdb::tree::ValueAccessor<const openvdb::FloatTree> sdf(surface->tree());
            for (auto it = leaf.beginValueOn(); it; ++it) {
                const float fog = openvdb::math::Clamp(-sdf.getValue(it.getCoord()) / trunc, 0.0f, 1.0f);
                if (fog > 0.0f) it.setValue(fog);
                else {
                    it.setValue(0.0f);
                    it.setValueOff();
                }
            }
        });
    }
    openvdb::tools::pruneInactive(density->tree());
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);

    openvdb::Vec3fGrid::Ptr color = scene.color->deepCopy();
    color->setName("color");
    color->setVectorType(openvdb::VEC_INVARIANT);

    // Labels on the observed voxels; all 0 (unlabeled) until the scene has a label grid.
    openvdb::Int32Grid::Ptr label = scene.label ? scene.label->deepCopy() : openvdb::Int32Grid::create(0);
    label->tree().topologyUnion(scene.sdf->tree());
    label->setTransform(scene.transform()->copy());
    label->setName("label");

    return {surface, density, color, label};
}

void exportDccVdb(const Scene& scene, const std::filesystem::path& file, const DccExportOptions& options)
{
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata(versionString()));
    meta.insertMeta("vdbpaint_classes", openvdb::StringMetadata(scene.classes.toText()));
    writeVdbAtomically(file, dccGrids(scene), meta, options.compression);
}

} // namespace vdbpaint
