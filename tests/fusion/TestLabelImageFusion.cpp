// Fusing a sequence's label images into gt_label / gt_instance.
#include "AnalyticFrames.h"
#include "../TestData.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/LabelImageFusion.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A wall 1 m in front of the camera, fused; its label images (left half class 3 / instance 7,
/// right half class 5 / instance 9) written beside the frame's (notional) depth file in @a dir.
struct LabelledWall {
    Scene scene{0.02, 0.08};
    RgbdFrame frame;

    explicit LabelledWall(const std::filesystem::path& dir)
    {
        frame = renderFrame(testCamera(), Pose::Identity(), planeHit(Eigen::Vector3d::UnitZ(), 1.0));
        frame.name = (dir / "frame-000000.depth.png").string();
        TsdfIntegrator integrator(scene, FusionParams{});
        integrator.integrate(frame);
        integrator.flush();
        cv::Mat classes(frame.depth.size(), CV_16UC1, cv::Scalar(3)), instances(frame.depth.size(), CV_16UC1, cv::Scalar(7));
        classes.colRange(frame.depth.cols / 2, frame.depth.cols).setTo(5);
        instances.colRange(frame.depth.cols / 2, frame.depth.cols).setTo(9);
        cv::imwrite((dir / "frame-000000.label.png").string(), classes);
        cv::imwrite((dir / "frame-000000.instance.png").string(), instances);
    }
};

} // namespace

TEST(LabelImageFusion, EachHalfOfAWallGetsItsClassAndInstance)
{
    TempDir tmp;
    LabelledWall wall(tmp.path);
    LabelImageFusion labels(wall.scene);
    labels.addFrame(wall.frame);
    EXPECT_GT(labels.voteCount(), 70000u);
    labels.writeTo(wall.scene);
    ASSERT_TRUE(wall.scene.gtLabel && wall.scene.gtInstance);
    EXPECT_GT(wall.scene.gtLabel->activeVoxelCount(), 1000u);
    const auto sdf = wall.scene.sdf->getConstAccessor();
    const auto instances = wall.scene.gtInstance->getConstAccessor();
    size_t left = 0, right = 0;
    for (auto it = wall.scene.gtLabel->cbeginValueOn(); it; ++it) {
        EXPECT_TRUE(sdf.isValueOn(it.getCoord()));
        const double x = wall.scene.gtLabel->indexToWorld(it.getCoord()).x();
        if (std::abs(x) < 0.03) continue; // the voxel column on the seam holds both
        const bool isLeft = x < 0;
        EXPECT_EQ(*it, isLeft ? 3 : 5) << "x = " << x;
        EXPECT_EQ(instances.getValue(it.getCoord()), isLeft ? 7 : 9) << "x = " << x;
        ++(isLeft ? left : right);
    }
    EXPECT_GT(left, 300u);
    EXPECT_GT(right, 300u);
}

TEST(LabelImageFusion, MissingOrMisshapenLabelImagesAreFrameErrorsNamingTheFile)
{
    TempDir tmp;
    LabelledWall wall(tmp.path);
    LabelImageFusion labels(wall.scene);
    cv::imwrite((tmp.path / "frame-000000.label.png").string(), cv::Mat(10, 10, CV_16UC1, cv::Scalar(1)));
    try {
        labels.addFrame(wall.frame);
        FAIL() << "a label image of another size was accepted";
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("frame-000000.label.png"), std::string::npos) << e.what();
    }
    std::filesystem::remove(tmp.path / "frame-000000.instance.png");
    cv::imwrite((tmp.path / "frame-000000.label.png").string(), cv::Mat(wall.frame.depth.size(), CV_16UC1, cv::Scalar(1)));
    try {
        labels.addFrame(wall.frame);
        FAIL() << "a missing instance image was accepted";
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("frame-000000.instance.png"), std::string::npos) << e.what();
    }
    EXPECT_EQ(labels.voteCount(), 0u);
    EXPECT_THROW(labelImagesBeside("depth/0001.png"), FrameError);
    EXPECT_EQ(labelImagesBeside("s/frame-000012.depth.exr").classes, std::filesystem::path("s/frame-000012.label.png"));
}
