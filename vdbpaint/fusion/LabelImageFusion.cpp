#include "vdbpaint/fusion/LabelImageFusion.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"

#include <fmt/format.h>

#include <algorithm>
#include <regex>

namespace vdbpaint {

namespace {

cv::Mat readIdsOfSize(const std::filesystem::path& file, const cv::Mat& depth)
{
    cv::Mat ids = readLabelImage(file);
    if (ids.size() != depth.size())
        throw FrameError(fmt::format("{}: label image is {}x{}, the depth image {}x{}", file.string(), ids.cols, ids.rows,
                                     depth.cols, depth.rows));
    return ids;
}

/// Keeps only the votes for voxels that are active in @a observed.
void keepObserved(std::vector<LabelVote>& votes, const openvdb::FloatGrid& observed)
{
    const openvdb::FloatGrid::ConstAccessor acc = observed.getConstAccessor();
    votes.erase(std::remove_if(votes.begin(), votes.end(), [&](const LabelVote& v) { return !acc.isValueOn(v.ijk); }),
                votes.end());
}

} // namespace

LabelImagePaths labelImagesBeside(const std::filesystem::path& depthFile)
{
    static const std::regex depthName(R"((frame-\d+)\.depth\.[A-Za-z]+)");
    std::smatch m;
    const std::string name = depthFile.filename().string();
    if (!std::regex_match(name, m, depthName))
        throw FrameError(fmt::format("{}: label images need 7-Scenes frame names (frame-NNNNNN.depth.png)", depthFile.string()));
    const std::filesystem::path dir = depthFile.parent_path();
    return {dir / (m[1].str() + ".label.png"), dir / (m[1].str() + ".instance.png")};
}

LabelImageFusion::LabelImageFusion(const Scene& scene) : mTransform(scene.transform()) {}

void LabelImageFusion::addFrame(const RgbdFrame& frame)
{
    const LabelImagePaths paths = labelImagesBeside(frame.name);
    const cv::Mat classes = readIdsOfSize(paths.classes, frame.depth);
    const cv::Mat instances = readIdsOfSize(paths.instances, frame.depth);
    const Intrinsics& k = frame.intrinsics;
    for (int v = 0; v < frame.depth.rows; ++v) {
        const float* depth = frame.depth.ptr<float>(v);
        const uint16_t* classRow = classes.ptr<uint16_t>(v);
        const uint16_t* instanceRow = instances.ptr<uint16_t>(v);
        for (int u = 0; u < frame.depth.cols; ++u) {
            const double d = depth[u];
            if (!(d > 0.0) || classRow[u] == 0) continue;
            const Eigen::Vector3d p = frame.cameraToWorld * Eigen::Vector3d((u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d);
            const openvdb::Coord ijk = mTransform->worldToIndexCellCentered(openvdb::Vec3d(p.x(), p.y(), p.z()));
            mClassVotes.push_back({ijk, classRow[u]});
            if (instanceRow[u] > 0) mInstanceVotes.push_back({ijk, instanceRow[u]});
        }
    }
}

void LabelImageFusion::writeTo(Scene& scene)
{
    keepObserved(mClassVotes, *scene.sdf);
    keepObserved(mInstanceVotes, *scene.sdf);
    scene.gtLabel = majorityVoteGrid(mClassVotes, mTransform, "gt_label");
    scene.gtInstance = majorityVoteGrid(mInstanceVotes, mTransform, "gt_instance");
}

} // namespace vdbpaint
