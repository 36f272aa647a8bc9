#include "vdbpaint/learn/GeometricContext.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/SdfGradient.h"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vdbpaint {

namespace internal {

constexpr float kContextNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kContextLeafLog2 = int(openvdb::FloatTree::LeafNodeType::LOG2DIM);
/// The footprint grid is coarsened so that its longer side has at most this many cells.
constexpr int kMaxFootprintCells = 4000;

/// Moments of the surface voxels of one leaf, in frame coordinates (x, y horizontal, z = height).
struct SurfaceMoments {
    double count = 0.0, upNormal = 0.0;
    double sum[3] = {0, 0, 0};
    double sumSq[6] = {0, 0, 0, 0, 0, 0}; ///< xx, xy, xz, yy, yz, zz

    void add(const Eigen::Vector3d& q, double normalUp)
    {
        count += 1.0;
        upNormal += normalUp;
        int k = 0;
        for (int a = 0; a < 3; ++a) {
            sum[a] += q[a];
            for (int b = a; b < 3; ++b) sumSq[k++] += q[a] * q[b];
        }
    }
    void merge(const SurfaceMoments& o)
    {
        count += o.count;
        upNormal += o.upNormal;
        for (int a = 0; a < 3; ++a) sum[a] += o.sum[a];
        for (int k = 0; k < 6; ++k) sumSq[k] += o.sumSq[k];
    }
};

/// The surface of the scene as the context needs it, per sdf leaf (in LeafManager order).
struct ContextSurface {
    std::vector<openvdb::Coord> origins;
    std::vector<SurfaceMoments> moments;
    std::vector<std::vector<Eigen::Vector2f>> footprint; ///< horizontal positions of surface voxels
    size_t surfaceVoxels = 0;
};

/// Frame coordinates q = linear * ijk + offset: the horizontal axes and height above the floor.
struct FrameMap {
    Eigen::Matrix3d linear;
    Eigen::Vector3d offset;
    Eigen::Matrix3d normalMap; ///< index-space gradient -> frame-space direction (J^-T, rows as linear)

    Eigen::Vector3d operator()(const openvdb::Coord& ijk) const
    {
        return linear * Eigen::Vector3d(ijk.x(), ijk.y(), ijk.z()) + offset;
    }
};

ContextSurface collectSurface(const Scene& scene, const FrameMap& map)
{
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    ContextSurface s;
    s.origins.resize(leaves.leafCount());
    s.moments.resize(leaves.leafCount());
    s.footprint.resize(leaves.leafCount());
    const float half = 0.5f * static_cast<float>(scene.voxelSize());
    leaves.foreach([&](const openvdb::FloatTree::LeafNodeType& leaf, size_t i) {
        const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
        s.origins[i] = leaf.origin();
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            if (!(std::abs(*it) < half)) continue;
            const openvdb::Vec3f g = bandSdfGradient(acc, it.getCoord(), *it);
            const Eigen::Vector3d n = map.normalMap * Eigen::Vector3d(g.x(), g.y(), g.z());
            if (!(n.norm() > 1e-12)) continue;
            const Eigen::Vector3d q = map(it.getCoord());
            s.moments[i].add(q, n.z() / n.norm());
            s.footprint[i].emplace_back(float(q.x()), float(q.y()));
        }
    });
    for (const SurfaceMoments& m : s.moments) s.surfaceVoxels += size_t(m.count);
    return s;
}

} // namespace internal

namespace {

using namespace internal;

FrameMap frameMap(const openvdb::math::Transform& xform, const SceneFrame& frame)
{
    const Eigen::Vector3f up = frame.up;
    const Eigen::Vector3f seed = std::abs(up.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    const Eigen::Vector3f ax = (seed - seed.dot(up) * up).normalized();
    const Eigen::Vector3f ay = up.cross(ax);
    Eigen::Matrix3d rows;
    rows.row(0) = ax.cast<double>().transpose();
    rows.row(1) = ay.cast<double>().transpose();
    rows.row(2) = up.cast<double>().transpose();
    const Eigen::Matrix3d jac = indexToWorldJacobian(xform);
    const openvdb::Vec3d w0 = xform.indexToWorld(openvdb::Vec3d(0.0));
    FrameMap map;
    map.linear = rows * jac;
    // Horizontal coordinates from the grid's origin, not the world's: the footprint and the moments
    // then round alike for any translation of the grid; vertical ones from the floor.
    const Eigen::Vector3d origin = rows * Eigen::Vector3d(w0.x(), w0.y(), w0.z());
    map.offset = Eigen::Vector3d(0, 0, origin.z() - frame.floorHeight);
    map.normalMap = rows * jac.inverse().transpose();
    return map;
}

/// The shape values of one block's moments (see the file comment), to @a out[0..5].
void shapeValues(const SurfaceMoments& m, float* out)
{
    if (m.count < 3.0) {
        std::fill(out, out + GeometricContext::kShapeValues, kContextNaN);
        return;
    }
    Eigen::Vector3d mean(m.sum[0], m.sum[1], m.sum[2]);
    mean /= m.count;
    Eigen::Matrix3d c;
    int k = 0;
    for (int a = 0; a < 3; ++a)
        for (int b = a; b < 3; ++b) c(a, b) = c(b, a) = m.sumSq[k++] / m.count - mean[a] * mean[b];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0); // ascending
    const double l1 = std::max(l[2], 1e-12);
    out[0] = float((l[2] - l[1]) / l1);
    out[1] = float((l[1] - l[0]) / l1);
    out[2] = float(l[0] / l1);
    out[3] = float(std::abs(eig.eigenvectors()(2, 0)));
    out[4] = float(std::sqrt(std::max(c(2, 2), 0.0)));
    out[5] = float(m.upNormal / m.count);
}

} // namespace

GeometricContext::GeometricContext(const Scene& scene, const SceneFrame& frame, GeometricContextParams params)
    : mParams(std::move(params))
{
    for (int s : mParams.blockLeaves)
        if (s < 1 || s > 9 || s % 2 == 0) throw InputError(fmt::format("geometric context: block size {} leaves is not odd in 1..9", s));
    if (!(mParams.footprintCell > 0.0) || !(mParams.closingRadius >= 0.0))
        throw InputError("geometric context: the footprint cell must be positive and the closing radius not negative");
    const FrameMap map = frameMap(*scene.transform(), frame);
    mIndexToFrame = map.linear.cast<float>();
    mFrameOffset = map.offset.cast<float>();
    const ContextSurface surface = collectSurface(scene, map);
    buildShapes(surface);
    if (surface.surfaceVoxels > 0) buildFootprint(surface); // else the footprint distance is NaN
}

void GeometricContext::buildFootprint(const ContextSurface& surface)
{
    float lo[2] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity()}, hi[2] = {-lo[0], -lo[1]};
    for (const auto& list : surface.footprint)
        for (const Eigen::Vector2f& p : list)
            for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    const float extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    mFootprintCell = std::max(static_cast<float>(mParams.footprintCell), extent / float(kMaxFootprintCells));
    const int close = static_cast<int>(std::ceil(mParams.closingRadius / mFootprintCell));
    const int pad = close + 2;
    mFootprintOriginX = lo[0] - float(pad) * mFootprintCell;
    mFootprintOriginY = lo[1] - float(pad) * mFootprintCell;
    const int cols = static_cast<int>((hi[0] - lo[0]) / mFootprintCell) + 1 + 2 * pad;
    const int rows = static_cast<int>((hi[1] - lo[1]) / mFootprintCell) + 1 + 2 * pad;
    cv::Mat occupied(rows, cols, CV_8U, cv::Scalar(0));
    for (const auto& list : surface.footprint)
        for (const Eigen::Vector2f& p : list)
            occupied.at<uint8_t>(int((p.y() - mFootprintOriginY) / mFootprintCell), int((p.x() - mFootprintOriginX) / mFootprintCell)) = 255;
    if (close > 0) {
        const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * close + 1, 2 * close + 1));
        cv::morphologyEx(occupied, occupied, cv::MORPH_CLOSE, disc);
    }
    // Outside: what the border reaches without crossing the outline; the rest is the room.
    cv::floodFill(occupied, cv::Point(0, 0), cv::Scalar(128));
    cv::Mat inside = occupied != 128;
    cv::distanceTransform(inside, mFootprintDistance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    mFootprintDistance *= mFootprintCell;
}

void GeometricContext::buildShapes(const ContextSurface& surface)
{
    const size_t leaves = surface.origins.size();
    mLeafIndex = openvdb::Int32Grid::create(-1);
    {
        openvdb::Int32Grid::Accessor acc = mLeafIndex->getAccessor();
        for (size_t i = 0; i < leaves; ++i) acc.setValue(surface.origins[i] >> kContextLeafLog2, int32_t(i));
    }
    const size_t perLeaf = size_t(kShapeValues) * mParams.blockLeaves.size();
    mShape.assign(leaves * perLeaf, kContextNaN);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves), [&](const tbb::blocked_range<size_t>& range) {
        openvdb::Int32Grid::ConstAccessor acc = mLeafIndex->getConstAccessor();
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const openvdb::Coord c = surface.origins[i] >> kContextLeafLog2;
            for (size_t s = 0; s < mParams.blockLeaves.size(); ++s) {
                const int h = mParams.blockLeaves[s] / 2;
                SurfaceMoments block;
                for (int x = -h; x <= h; ++x)
                    for (int y = -h; y <= h; ++y)
                        for (int z = -h; z <= h; ++z) {
                            int32_t j = -1;
                            if (acc.probeValue(c.offsetBy(x, y, z), j)) block.merge(surface.moments[size_t(j)]);
                        }
                shapeValues(block, &mShape[i * perLeaf + s * kShapeValues]);
            }
        }
    });
}

const float* GeometricContext::leafShape(const openvdb::Coord& ijk) const
{
    const int32_t i = mLeafIndex->tree().getValue(ijk >> kContextLeafLog2);
    return i < 0 ? nullptr : &mShape[size_t(i) * size_t(kShapeValues) * mParams.blockLeaves.size()];
}

void GeometricContext::roomValues(const openvdb::Coord& ijk, float* out) const
{
    if (mFootprintDistance.empty()) {
        out[0] = kContextNaN;
        return;
    }
    const Eigen::Vector3f q = mIndexToFrame * Eigen::Vector3f(float(ijk.x()), float(ijk.y()), float(ijk.z())) + mFrameOffset;
    const int col = static_cast<int>(std::floor((q.x() - mFootprintOriginX) / mFootprintCell));
    const int row = static_cast<int>(std::floor((q.y() - mFootprintOriginY) / mFootprintCell));
    const bool inGrid = row >= 0 && col >= 0 && row < mFootprintDistance.rows && col < mFootprintDistance.cols;
    out[0] = inGrid ? mFootprintDistance.at<float>(row, col) : 0.0f;
}

void GeometricContext::values(const openvdb::Coord& ijk, float* out) const
{
    const int shapes = kShapeValues * int(mParams.blockLeaves.size());
    if (const float* shape = leafShape(ijk)) std::copy(shape, shape + shapes, out);
    else std::fill(out, out + shapes, kContextNaN);
    roomValues(ijk, out + shapes);
}

} // namespace vdbpaint
