#include "vdbpaint/label/Enclose.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/render/RayCaster.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace vdbpaint {

namespace internal {

class EncloseUnarySource : public UnarySource {
public:
    EncloseUnarySource(int classId, openvdb::FloatGrid::Ptr foreground) : mClass(classId), mForeground(std::move(foreground)) {}

    void leafUnaries(const openvdb::Coord& origin, UnaryCosts* costs, LeafMask& covered) const override
    {
        const auto* leaf = mForeground->tree().probeConstLeaf(origin);
        if (!leaf) return;
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            UnaryCosts& u = costs[it.pos()];
            u.count = 1;
            u.classes[0] = static_cast<uint8_t>(mClass);
            u.costs[0] = -std::log(*it);
            u.otherCost = -std::log(1.0f - *it);
            covered.setOn(it.pos());
        }
    }

private:
    int mClass;
    openvdb::FloatGrid::Ptr mForeground; ///< P_E(fg | a) on the bounding volume
};

cv::Ptr<cv::ml::EM> fitColourModel(const cv::Mat& samples)
{
    cv::Ptr<cv::ml::EM> em = cv::ml::EM::create();
    em->setClustersNumber(std::min(5, samples.rows / 20));
    em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_DIAGONAL);
    em->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-4));
    em->trainEM(samples);
    return em;
}

} // namespace internal

std::shared_ptr<const UnarySource> encloseUnary(const Scene& scene, const Stroke& stroke)
{
    const std::string where = fmt::format("{}:{}: enclose stroke", stroke.source.empty() ? "strokes" : stroke.source, stroke.line);
    Intrinsics k = stroke.intrinsics;
    const RenderedView view = rayCast(scene, k, stroke.cameraToWorld);

    std::vector<cv::Point> polygon, hull;
    for (const Eigen::Vector2d& p : stroke.polygon) polygon.emplace_back(cvRound(p.x()), cvRound(p.y()));
    cv::convexHull(polygon, hull);
    cv::Mat inside = cv::Mat::zeros(view.depth.size(), CV_8UC1);
    cv::fillConvexPoly(inside, hull, cv::Scalar(255));

    // Colour models, GrabCut-style: the foreground model starts from every pixel inside the hull,
    // which includes background around the object; pixels inside that the background model
    // explains better are moved to the background sample and both models are refitted.
    std::vector<cv::Vec3f> inner, outer;
    float nearest = std::numeric_limits<float>::max(), farthest = 0.0f;
    for (int v = 0; v < view.depth.rows; ++v)
        for (int u = 0; u < view.depth.cols; ++u) {
            const float d = view.depth.at<float>(v, u);
            if (!(d > 0)) continue;
            // Dithered by up to one 8-bit step (a fixed pattern): uniform regions would otherwise
            // give EM zero variances and meaningless likelihoods.
            const cv::Vec3b c = view.color.at<cv::Vec3b>(v, u);
            const uint32_t h = (static_cast<uint32_t>(u) * 73856093u) ^ (static_cast<uint32_t>(v) * 19349663u);
            const auto dither = [&](int shift) { return static_cast<float>(((h * 2654435761u) >> shift) & 255u) / 255.0f - 0.5f; };
            const cv::Vec3f rgb((c[0] + dither(8)) / 255.0f, (c[1] + dither(16)) / 255.0f, (c[2] + dither(24)) / 255.0f);
            if (inside.at<uint8_t>(v, u)) {
                inner.push_back(rgb);
                nearest = std::min(nearest, d);
                farthest = std::max(farthest, d);
            } else if ((u + v) % 4 == 0) { // subsampled: bounds EM's cost
                outer.push_back(rgb);
            }
        }
    if (inner.size() < 50 || outer.size() < 50)
        throw InputError(fmt::format("{}: the polygon covers {} surface pixels and leaves {} outside; both must be >= 50",
                                     where, inner.size(), outer.size() * 4));
    cv::setRNGSeed(1); // EM's k-means initialisation
    const cv::Mat innerSamples = cv::Mat(inner).reshape(1), outerSamples = cv::Mat(outer).reshape(1);
    cv::Ptr<cv::ml::EM> fgModel = internal::fitColourModel(innerSamples);
    cv::Ptr<cv::ml::EM> bgModel = internal::fitColourModel(outerSamples);
    cv::Mat probs;
    for (int round = 0; round < 3; ++round) {
        cv::Mat fgSamples, bgSamples = outerSamples.clone();
        for (int i = 0; i < innerSamples.rows; ++i) {
            const cv::Mat row = innerSamples.row(i);
            const bool fg = fgModel->predict2(row, probs)[0] >= bgModel->predict2(row, probs)[0];
            (fg ? fgSamples : bgSamples).push_back(row);
        }
        if (fgSamples.rows < 50) break; // nothing distinct inside: keep the models we have
        fgModel = internal::fitColourModel(fgSamples);
        bgModel = internal::fitColourModel(bgSamples);
    }

    // Bounding volume: band voxels projecting into the hull's rectangle within the seen depths.
    const cv::Rect box = cv::boundingRect(hull);
    const float margin = static_cast<float>(scene.truncation());
    const Pose worldToCamera = stroke.cameraToWorld.inverse();
    const float trunc = static_cast<float>(scene.truncation());
    openvdb::FloatGrid::Ptr foreground = openvdb::FloatGrid::create(0.0f);
    foreground->setTransform(scene.transform());
    std::mutex merge;
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(scene.sdf->tree());
    const openvdb::Vec3fTree& colorTree = scene.color->tree();
    leaves.foreach([&](const openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        const auto* colorLeaf = colorTree.probeConstLeaf(leaf.origin());
        if (!colorLeaf) return;
        std::vector<std::pair<openvdb::Index, float>> out;
        cv::Mat sample(1, 3, CV_32F), likelihoods;
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            if (!(std::abs(*it) < trunc)) continue;
            const openvdb::Vec3d w = scene.transform()->indexToWorld(it.getCoord());
            const Eigen::Vector3d c = worldToCamera * Eigen::Vector3d(w.x(), w.y(), w.z());
            if (c.z() < nearest - margin || c.z() > farthest + margin) continue;
            const double u = k.fx * c.x() / c.z() + k.cx, v = k.fy * c.y() / c.z() + k.cy;
            if (u < box.x || v < box.y || u >= box.x + box.width || v >= box.y + box.height) continue;
            const openvdb::Vec3f a = colorLeaf->getValue(it.pos());
            for (int ch = 0; ch < 3; ++ch) sample.at<float>(0, ch) = a[ch];
            const double logFg = fgModel->predict2(sample, likelihoods)[0];
            const double logBg = bgModel->predict2(sample, likelihoods)[0];
            const double pe = 1.0 / (1.0 + std::exp(std::clamp(logBg - logFg, -50.0, 50.0)));
            out.emplace_back(it.pos(), static_cast<float>(std::clamp(pe, 0.01, 0.99)));
        }
        if (out.empty()) return;
        std::lock_guard<std::mutex> lock(merge);
        auto* target = foreground->tree().touchLeaf(leaf.origin());
        for (const auto& [pos, pe] : out) target->setValueOn(pos, pe);
    });
    if (foreground->activeVoxelCount() == 0) throw InputError(fmt::format("{}: no band voxel lies inside the polygon", where));
    return std::make_shared<internal::EncloseUnarySource>(stroke.classId, foreground);
}

} // namespace vdbpaint
