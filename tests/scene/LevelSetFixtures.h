#pragma once
// A level set as another tool writes it: OpenVDB's createLevelSetSphere, moved by a translation,
// with a Houdini "Cd" colour grid (the import tests of scene/ and cli/).
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <string>

namespace vdbpaint::test {

inline const openvdb::Vec3f kSphereRed(0.9f, 0.1f, 0.1f), kSphereBlue(0.1f, 0.1f, 0.9f);

/// A 0.3 m sphere at 2 cm voxels around @a centre, named @a name, its transform translated by
/// @a offset, and a "Cd" grid red for x below the (moved) centre and blue above.
inline openvdb::GridPtrVec movedColouredSphere(const openvdb::Vec3f& centre, const openvdb::Vec3d& offset, const std::string& name)
{
    openvdb::FloatGrid::Ptr sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.3f, centre, 0.02f, 3.0f);
    sphere->setName(name);
    openvdb::math::Transform::Ptr moved = sphere->transform().copy();
    moved->postTranslate(offset);
    sphere->setTransform(moved);
    openvdb::Vec3fGrid::Ptr cd = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.0f));
    cd->setName("Cd");
    cd->setTransform(moved);
    cd->tree().topologyUnion(sphere->tree());
    for (auto it = cd->beginValueOn(); it; ++it)
        it.setValue(moved->indexToWorld(it.getCoord()).x() < centre.x() + offset.x() ? kSphereRed : kSphereBlue);
    return {sphere, cd};
}

} // namespace vdbpaint::test
