#include "vdbpaint/track/internal/OpenCvIcp.h"

#include <opencv2/rgbd.hpp>

namespace vdbpaint::internal {

namespace {

template <typename OdometryType>
cv::Ptr<cv::rgbd::Odometry> withMotionLimits(cv::Ptr<OdometryType> odometry, const OpenCvIcpSettings& settings)
{
    odometry->setMaxTranslation(settings.maxTranslation);
    odometry->setMaxRotation(settings.maxRotationDegrees);
    return odometry;
}

/// OpenCV's odometry with our settings: RgbdICPOdometry when @a withIntensity, else ICPOdometry.
cv::Ptr<cv::rgbd::Odometry> openCvOdometry(const Intrinsics& camera, const OpenCvIcpSettings& settings, bool withIntensity)
{
    const cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    // All points, not OpenCV's default 7 %: the comparison is of accuracy.
    constexpr float kAllPoints = 1.0f;
    // OpenCV's default: pixels with a smaller 8-bit Sobel gradient have no photometric residual.
    const std::vector<float> minGradients(settings.icp.iterations.size(), 10.0f);
    if (withIntensity)
        return withMotionLimits(cv::makePtr<cv::rgbd::RgbdICPOdometry>(K, settings.minDepth, settings.maxDepth,
                                                                       settings.icp.maxDistance, kAllPoints, settings.icp.iterations,
                                                                       minGradients, cv::rgbd::Odometry::RIGID_BODY_MOTION),
                                settings);
    return withMotionLimits(cv::makePtr<cv::rgbd::ICPOdometry>(K, settings.minDepth, settings.maxDepth, settings.icp.maxDistance,
                                                               kAllPoints, settings.icp.iterations,
                                                               cv::rgbd::Odometry::RIGID_BODY_MOTION),
                            settings);
}

} // namespace

IcpSolution alignWithOpenCv(const cv::Mat& frameDepth, const cv::Mat& modelDepth, const Intrinsics& camera,
                            const std::vector<PointLevel>& source, const std::vector<PointLevel>& target,
                            const Eigen::Isometry3d& initial, const OpenCvIcpSettings& settings, const cv::Mat& frameGrey,
                            const cv::Mat& referenceGrey)
{
    const bool withIntensity = !frameGrey.empty() && !referenceGrey.empty();
    const cv::Ptr<cv::rgbd::Odometry> odometry = openCvOdometry(camera, settings, withIntensity);
    cv::Mat init(4, 4, CV_64FC1), Rt;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) init.at<double>(r, c) = initial.matrix()(r, c);
    const cv::Mat noMask;
    const bool ok = odometry->compute(frameGrey, frameDepth, noMask, referenceGrey, modelDepth, noMask, Rt, init);

    IcpSolution solution;
    solution.wellPosed = ok;
    if (ok) {
        Eigen::Matrix4d m;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) m(r, c) = Rt.at<double>(r, c);
        solution.sourceToTarget.matrix() = m;
    } else {
        solution.sourceToTarget = initial;
    }
    const IcpSolution counted = evaluateAlignment(source, target, solution.sourceToTarget, settings.icp);
    solution.inliers = counted.inliers;
    solution.sourcePoints = counted.sourcePoints;
    solution.rmse = counted.rmse;
    return solution;
}

} // namespace vdbpaint::internal
