#include "vdbpaint/render/RayCaster.h"

#include "vdbpaint/core/Palette.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vdbpaint {

namespace internal {

/// Smallest step inside the band, voxels: keeps the march moving where the distance is near 0.
constexpr double kMinBandStepVoxels = 0.5;
/// Fraction of the stored distance stepped inside the band: the fused TSDF is a distance along
/// the camera rays, which overstates the distance to an oblique surface, so a full step could
/// jump a thin surface.
constexpr double kBandStepFraction = 0.7;
/// Step through an allocated leaf's unobserved voxels, voxels: one, so no observed voxel is skipped.
constexpr double kUnobservedStepVoxels = 1.0;
/// How far past the face of an empty leaf or node a jump lands, voxels: just inside the next one.
constexpr double kExitSliverVoxels = 0.01;

struct RayMarcher {
    const Scene& scene;
    openvdb::FloatGrid::ConstAccessor sdf;
    openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sdfSampler;
    double voxel, trunc;
    Eigen::Vector3d gridOrigin; ///< world position of voxel (0, 0, 0), metres

    using LeafT = openvdb::FloatTree::LeafNodeType;
    using LowerNode = openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType;

    explicit RayMarcher(const Scene& s)
        : scene(s), sdf(s.sdf->getConstAccessor()), sdfSampler(sdf, s.sdf->transform()), voxel(s.voxelSize()),
          trunc(s.truncation())
    {
        const openvdb::Vec3d o = s.indexOrigin();
        gridOrigin = Eigen::Vector3d(o.x(), o.y(), o.z());
    }

    /// Distance along the ray of the first front-facing surface, or a negative value for none.
    double march(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double tMin, double tMax)
    {
        const double inv = 1.0 / voxel;
        double t = tMin, tPrev = -1.0;
        float prev = 0.0f;
        bool prevObserved = false;
        while (t < tMax) {
            const Eigen::Vector3d p = origin + t * dir;
            const Eigen::Vector3d index = (p - gridOrigin) * inv;
            const openvdb::Coord ijk(static_cast<int>(std::floor(index.x() + 0.5)),
                                     static_cast<int>(std::floor(index.y() + 0.5)),
                                     static_cast<int>(std::floor(index.z() + 0.5)));
            float value;
            const bool observed = sdf.probeValue(ijk, value);
            if (observed && prevObserved && prev > 0.0f && value <= 0.0f) {
                // Secant refinement between the last two samples on the interpolated field.
                const float f0 = sdfSampler.wsSample(toVdb(origin + tPrev * dir));
                const float f1 = sdfSampler.wsSample(toVdb(p));
                if (f0 > 0.0f && f1 <= 0.0f) return tPrev + (t - tPrev) * f0 / (f0 - f1);
                return t;
            }
            double step;
            if (observed) step = std::max(kMinBandStepVoxels * voxel, kBandStepFraction * double(value));
            else if (sdf.probeConstLeaf(ijk)) step = kUnobservedStepVoxels * voxel;
            else {
                // Empty space: jump to where the ray leaves the empty leaf, or the empty node of
                // 16^3 leaves around it (most of a room's air), plus a sliver.
                const int dim = sdf.probeConstNode<LowerNode>(ijk) ? int(LeafT::DIM) : int(LowerNode::DIM);
                step = exitDistance(p, dir, ijk & ~(dim - 1), dim) + kExitSliverVoxels * voxel;
            }
            prevObserved = observed;
            prev = value;
            tPrev = t;
            t += step;
        }
        return -1.0;
    }

    /// Distance from @a p along @a dir to where the ray leaves the box of @a dim voxels a side
    /// starting at index @a origin (voxel i spans world gridOrigin + [(i - 0.5) voxel, (i + 0.5) voxel]).
    double exitDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, const openvdb::Coord& origin, int dim) const
    {
        double t = std::numeric_limits<double>::max();
        for (int a = 0; a < 3; ++a) {
            if (dir[a] == 0.0) continue;
            const double face = gridOrigin[a] + (dir[a] > 0 ? origin[a] + dim - 0.5 : origin[a] - 0.5) * voxel;
            t = std::min(t, (face - p[a]) / dir[a]);
        }
        return std::max(t, 0.0);
    }

    static openvdb::Vec3d toVdb(const Eigen::Vector3d& v) { return openvdb::Vec3d(v.x(), v.y(), v.z()); }
};

} // namespace internal

RenderedView rayCast(const Scene& scene, const Intrinsics& camera, const Pose& cameraToWorld,
                     const openvdb::Int32Grid* labels, const RayCastOptions& options)
{
    RenderedView view;
    const int w = camera.width, h = camera.height;
    view.depth = cv::Mat::zeros(h, w, CV_32FC1);
    view.normal = cv::Mat::zeros(h, w, CV_8UC3);
    view.color = cv::Mat::zeros(h, w, CV_8UC3);
    view.label = cv::Mat::zeros(h, w, CV_8UC3);
    view.labelIds = cv::Mat::zeros(h, w, CV_32SC1);
    const Eigen::Matrix3d rot = cameraToWorld.linear();
    const Eigen::Vector3d origin = cameraToWorld.translation();

    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
        internal::RayMarcher marcher(scene);
        // GridSampler keeps a reference to its accessor: the accessor must outlive it.
        const openvdb::Vec3fGrid::ConstAccessor colorAcc = scene.color->getConstAccessor();
        openvdb::tools::GridSampler<openvdb::Vec3fGrid::ConstAccessor, openvdb::tools::BoxSampler> colorSampler(
            colorAcc, scene.color->transform());
        std::unique_ptr<openvdb::Int32Grid::ConstAccessor> labelAcc;
        if (labels) labelAcc = std::make_unique<openvdb::Int32Grid::ConstAccessor>(labels->getConstAccessor());
        const double e = scene.voxelSize();
        for (int v = rows.begin(); v < rows.end(); ++v) {
            for (int u = 0; u < w; ++u) {
                const Eigen::Vector3d rayCam((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
                const double norm = rayCam.norm();
                const Eigen::Vector3d dir = rot * (rayCam / norm);
                // t is metres along the ray; depth along the optical axis is t / norm.
                const double t = marcher.march(origin, dir, options.minDepth * norm, options.maxDepth * norm);
                if (t < 0) continue;
                const Eigen::Vector3d p = origin + t * dir;
                view.depth.at<float>(v, u) = static_cast<float>(t / norm);
                const auto sample = [&](double dx, double dy, double dz) {
                    return marcher.sdfSampler.wsSample(openvdb::Vec3d(p.x() + dx, p.y() + dy, p.z() + dz));
                };
                // Central differences of the trilinear field at the hit point, not of the nearest
                // voxels (scene/SdfGradient.h): the normal then varies smoothly across a voxel.
                Eigen::Vector3d n(sample(e, 0, 0) - sample(-e, 0, 0), sample(0, e, 0) - sample(0, -e, 0),
                                  sample(0, 0, e) - sample(0, 0, -e));
                if (n.squaredNorm() > 0) n.normalize();
                auto& nrm = view.normal.at<cv::Vec3b>(v, u);
                for (int k = 0; k < 3; ++k) nrm[k] = static_cast<uint8_t>(std::lround((n[k] + 1.0) * 127.5));
                const openvdb::Vec3f c = colorSampler.wsSample(openvdb::Vec3d(p.x(), p.y(), p.z()));
                auto& col = view.color.at<cv::Vec3b>(v, u);
                for (int k = 0; k < 3; ++k)
                    col[k] = static_cast<uint8_t>(openvdb::math::Clamp(c[k] * 255.0f + 0.5f, 0.0f, 255.0f));
                int id = 0;
                if (labelAcc) {
                    const openvdb::Vec3d idx = labels->transform().worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()));
                    id = labelAcc->getValue(openvdb::Coord::round(idx));
                }
                view.labelIds.at<int32_t>(v, u) = id;
                const ClassInfo* info = scene.classes.find(id);
                const std::array<uint8_t, 3> lc = info ? info->color : defaultClassColor(id);
                view.label.at<cv::Vec3b>(v, u) = cv::Vec3b(lc[0], lc[1], lc[2]);
            }
        }
    });
    return view;
}

} // namespace vdbpaint
