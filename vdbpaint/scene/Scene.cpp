#include "vdbpaint/scene/Scene.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/LabelSource.h"
#include "vdbpaint/scene/VolumeCheck.h"
#include "vdbpaint/scene/internal/VdbLayout.h"

#include <fmt/format.h>
#include <openvdb/tools/ValueTransformer.h>

#include <openvdb/io/Archive.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <mutex>

namespace vdbpaint {

namespace {
/// The Int32 grids of a scene by their names in the file.
const std::array<std::pair<const char*, openvdb::Int32Grid::Ptr Scene::*>, 7> kLabelGrids{{
    {"label", &Scene::label},
    {"user_label", &Scene::userLabel},
    {"gt_label", &Scene::gtLabel},
    {"gt_instance", &Scene::gtInstance},
    {"forest_label", &Scene::forestLabel},
    {"segment", &Scene::segment},
    {"label_source", &Scene::labelSource},
}};
} // namespace

const char* versionString() { return "vdbpaint 0.1.0"; }

void initializeOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

Scene::Scene(double voxelSize, double truncation)
    : mVoxelSize(voxelSize), mTruncation(truncation)
{
    initializeOpenVdb();
    if (!(voxelSize > 0) || !(truncation > 0) || !std::isfinite(voxelSize) || !std::isfinite(truncation))
        throw InputError(fmt::format("voxel size ({}) and truncation ({}) must be positive", voxelSize, truncation));
    if (voxelSize < kMinVoxelSize || voxelSize > kMaxVoxelSize)
        throw InputError(fmt::format("voxel size {} m is outside {}-{} m", voxelSize, kMinVoxelSize, kMaxVoxelSize));
    mTransform = openvdb::math::Transform::createLinearTransform(voxelSize);
    sdf = openvdb::FloatGrid::create(static_cast<float>(truncation));
    sdf->setName("sdf");
    sdf->setGridClass(openvdb::GRID_LEVEL_SET);
    sdf->setTransform(mTransform);
    weight = openvdb::FloatGrid::create(0.0f);
    weight->setName("weight");
    weight->setTransform(mTransform);
    color = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.0f));
    color->setName("color");
    color->setTransform(mTransform);
}

openvdb::Index64 Scene::memoryBytes() const
{
    openvdb::Index64 bytes = sdf->memUsage() + weight->memUsage() + color->memUsage();
    for (const auto& [name, member] : kLabelGrids)
        if (this->*member) bytes += (this->*member)->memUsage();
    if (labelQ) bytes += labelQ->memUsage();
    return bytes;
}

openvdb::Int32Grid::Ptr Scene::createLabelGrid(const std::string& name) const
{
    openvdb::Int32Grid::Ptr grid = openvdb::Int32Grid::create(0);
    grid->setName(name);
    grid->setTransform(mTransform);
    return grid;
}

namespace {

/// openvdb::io::File::write never checks its stream, so a full disk would go unnoticed. This
/// archive writes the same seekable file format into a stream the caller checks.
class CheckedVdbArchive : public openvdb::io::Archive {
public:
    void writeTo(std::ostream& out, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta) const
    {
        Archive::write(out, grids, /*seekable=*/true, meta);
    }
};

uint32_t compressionFlags(const std::string& compression)
{
    if (compression == "blosc") return openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
    if (compression == "zip") return openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
    if (compression == "none") return openvdb::io::COMPRESS_NONE;
    throw InputError(fmt::format("unknown compression '{}' (use blosc, zip or none)", compression));
}

} // namespace

void writeVdbAtomically(const std::filesystem::path& file, const openvdb::GridPtrVec& grids,
                        const openvdb::MetaMap& meta, const std::string& compression)
{
    initializeOpenVdb();
    CheckedVdbArchive archive;
    archive.setCompression(compressionFlags(compression));
    writeFileAtomically(file, [&](std::ostream& out) {
        try {
            archive.writeTo(out, grids, meta);
        } catch (const openvdb::Exception& e) {
            throw InputError(fmt::format("{}: cannot write: {}", file.string(), e.what()));
        }
    });
}

openvdb::GridPtrVecPtr readVdb(const std::filesystem::path& file, openvdb::MetaMap::Ptr* meta)
{
    initializeOpenVdb();
    if (!std::filesystem::exists(file)) throw InputError(fmt::format("{}: no such file", file.string()));
    if (std::filesystem::is_directory(file)) throw InputError(fmt::format("{}: is a folder, expected a .vdb file", file.string()));
    {
        std::ifstream in(file, std::ios::binary);
        char magic[8] = {};
        in.read(magic, 8);
        // OpenVDB files start with the 64-bit magic number 0x56444220 ("VDB " little-endian).
        if (!in || !(magic[0] == ' ' && magic[1] == 'B' && magic[2] == 'D' && magic[3] == 'V'))
            throw InputError(fmt::format("{}: not an OpenVDB file", file.string()));
    }
    try {
        // A stream that throws at end of file: OpenVDB does not check its reads, so a truncated
        // file would otherwise hand it garbage lengths (a multi-gigabyte string, seen in tests).
        std::ifstream in(file, std::ios::binary);
        in.exceptions(std::ios::failbit | std::ios::badbit | std::ios::eofbit);
        return internal::readCheckedVdb(in, file, meta);
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        std::string why = e.what();
        if (why.size() > 200) why = why.substr(0, 200) + "...";
        throw InputError(fmt::format("{}: damaged or unreadable VDB file ({})", file.string(), why));
    }
}

void Scene::save(const std::filesystem::path& file) const
{
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata(versionString()));
    meta.insertMeta("vdbpaint_voxel_size", openvdb::DoubleMetadata(mVoxelSize));
    meta.insertMeta("vdbpaint_truncation", openvdb::DoubleMetadata(mTruncation));
    meta.insertMeta("vdbpaint_classes", openvdb::StringMetadata(classes.toText()));
    openvdb::GridPtrVec grids{sdf, weight, color};
    for (const auto& [name, member] : kLabelGrids)
        if (this->*member) grids.push_back(this->*member);
    if (label && !labelSource) {
        // Labels without their provenance (a volume from before label_source): derived, so that
        // every saved volume with labels has it.
        Scene derived = *this;
        ensureLabelSource(derived);
        grids.push_back(derived.labelSource);
    }
    if (labelQ) grids.push_back(labelQ);
    meta.insertMeta("vdbpaint_checksum", openvdb::StringMetadata(volumeChecksum(grids)));
    writeVdbAtomically(file, grids, meta);
}

Scene Scene::load(const std::filesystem::path& file)
{
    openvdb::MetaMap::Ptr meta;
    openvdb::GridPtrVecPtr grids = readVdb(file, &meta);
    if (const std::vector<std::string> problems = volumeProblems(*grids, *meta); !problems.empty())
        throw InputError(fmt::format("{}: {}{}", file.string(), problems.front(),
                                     problems.size() == 1 ? "" : fmt::format(" (and {} more problems: 'vdbpaint info --check {}' lists them)",
                                                                             problems.size() - 1, file.string())));
    return fromCheckedGrids(*grids, *meta, file.string());
}

Scene Scene::fromCheckedGrids(const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta, const std::string& source)
{
    openvdb::FloatGrid::Ptr sdf, weight;
    openvdb::Vec3fGrid::Ptr color;
    std::map<std::string, openvdb::Int32Grid::Ptr> labelGrids;
    openvdb::Int64Grid::Ptr labelQ;
    for (auto& g : grids) {
        if (g->getName() == "sdf") sdf = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        else if (g->getName() == "weight") weight = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        else if (g->getName() == "color") color = openvdb::gridPtrCast<openvdb::Vec3fGrid>(g);
        else if (auto int32 = openvdb::gridPtrCast<openvdb::Int32Grid>(g)) labelGrids[g->getName()] = int32;
        else if (g->getName() == "label_q") labelQ = openvdb::gridPtrCast<openvdb::Int64Grid>(g);
    }
    const double voxel = sdf->voxelSize()[0];
    double trunc = sdf->background();
    if (auto m = meta.getMetadata<openvdb::DoubleMetadata>("vdbpaint_truncation")) trunc = m->value();
    if (!(trunc > 0) || !std::isfinite(trunc))
        throw InputError(fmt::format("{}: metadata vdbpaint_truncation is {}, not a positive number", source, trunc));
    Scene scene(voxel, trunc);
    scene.mTransform = sdf->transformPtr();
    scene.sdf = sdf;
    if (weight) scene.weight = weight;
    else {
        // A plain level set: every active voxel counts as observed once.
        scene.weight = openvdb::FloatGrid::create(0.0f);
        scene.weight->setName("weight");
        scene.weight->tree().topologyUnion(sdf->tree());
        openvdb::tools::foreach(scene.weight->beginValueOn(), [](const openvdb::FloatGrid::ValueOnIter& it) { it.setValue(1.0f); });
    }
    if (color) scene.color = color;
    for (const auto& [name, member] : kLabelGrids)
        if (auto it = labelGrids.find(name); it != labelGrids.end()) scene.*member = it->second;
    scene.labelQ = labelQ;
    if (auto m = meta.getMetadata<openvdb::StringMetadata>("vdbpaint_classes")) {
        std::istringstream text(m->value());
        scene.classes = ClassTable::parse(text, source + " (metadata vdbpaint_classes)");
    }
    scene.weight->setTransform(scene.mTransform);
    scene.color->setTransform(scene.mTransform);
    for (const auto& [name, member] : kLabelGrids)
        if (scene.*member) (scene.*member)->setTransform(scene.mTransform);
    if (scene.labelQ) scene.labelQ->setTransform(scene.mTransform);
    return scene;
}

} // namespace vdbpaint
