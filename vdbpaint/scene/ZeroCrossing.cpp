#include "vdbpaint/scene/ZeroCrossing.h"

#include <cmath>

namespace vdbpaint {

bool cornersActive(const openvdb::FloatGrid::ConstAccessor& acc, const openvdb::Vec3d& index)
{
    const openvdb::Coord lo = openvdb::Coord::floor(index);
    for (int c = 0; c < 8; ++c)
        if (!acc.isValueOn(lo.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1))) return false;
    return true;
}

double sampleWithGradient(const openvdb::FloatGrid::ConstAccessor& acc, const openvdb::Vec3d& index,
                          openvdb::Vec3d& gradient)
{
    const openvdb::Coord lo = openvdb::Coord::floor(index);
    const openvdb::Vec3d f = index - lo.asVec3d();
    double value = 0.0;
    gradient = openvdb::Vec3d(0.0);
    for (int c = 0; c < 8; ++c) {
        const int bx = c & 1, by = (c >> 1) & 1, bz = (c >> 2) & 1;
        const double v = acc.getValue(lo.offsetBy(bx, by, bz));
        const double wx = bx ? f.x() : 1.0 - f.x(), wy = by ? f.y() : 1.0 - f.y(), wz = bz ? f.z() : 1.0 - f.z();
        value += v * wx * wy * wz;
        gradient += v * openvdb::Vec3d((bx ? 1 : -1) * wy * wz, wx * (by ? 1 : -1) * wz, wx * wy * (bz ? 1 : -1));
    }
    return value;
}

std::optional<openvdb::Vec3d> ontoZeroCrossing(const openvdb::FloatGrid::ConstAccessor& acc, openvdb::Vec3d index)
{
    for (int step = 0; step < 16; ++step) {
        if (!cornersActive(acc, index)) return std::nullopt;
        openvdb::Vec3d gradient;
        const double value = sampleWithGradient(acc, index, gradient);
        const double g2 = gradient.lengthSqr();
        if (!(g2 > 0.0)) return std::nullopt;
        openvdb::Vec3d move = gradient * (value / g2);
        const double length = move.length();
        if (length > 1.0) move /= length;
        index -= move;
        if (length < 1e-4) return cornersActive(acc, index) ? std::optional<openvdb::Vec3d>(index) : std::nullopt;
    }
    return std::nullopt;
}

} // namespace vdbpaint
