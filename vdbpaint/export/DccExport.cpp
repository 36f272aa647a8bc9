#include "vdbpaint/export/DccExport.h"

#include "vdbpaint/export/Surface.h"

#include <openvdb/tools/LevelSetUtil.h>

namespace vdbpaint {

openvdb::GridPtrVec dccGrids(const Scene& scene)
{
    openvdb::FloatGrid::Ptr surface = redistancedSurface(scene);

    openvdb::FloatGrid::Ptr density = surface->deepCopy();
    openvdb::tools::sdfToFogVolume(*density);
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
    meta.insertMeta("vdbpaint_classes", openvdb::StringMetadata("0 background 0 0 0\n"));
    writeVdbAtomically(file, dccGrids(scene), meta, options.compression);
}

} // namespace vdbpaint
