#include "vdbpaint/track/internal/IntensityMaps.h"

#include <opencv2/imgproc.hpp>

namespace vdbpaint::internal {

namespace {

/// 2x2 block averages (odd last rows and columns dropped, as halveDepth drops them).
cv::Mat halveIntensity(const cv::Mat& image)
{
    cv::Mat half;
    cv::resize(image(cv::Rect(0, 0, image.cols / 2 * 2, image.rows / 2 * 2)), half, cv::Size(image.cols / 2, image.rows / 2),
               0, 0, cv::INTER_AREA);
    return half;
}

IntensityLevel withGradients(const cv::Mat& intensity)
{
    IntensityLevel level;
    level.intensity = intensity;
    level.gradX = cv::Mat::zeros(intensity.size(), CV_32FC1);
    level.gradY = cv::Mat::zeros(intensity.size(), CV_32FC1);
    for (int v = 1; v + 1 < intensity.rows; ++v) {
        const float* above = intensity.ptr<float>(v - 1);
        const float* row = intensity.ptr<float>(v);
        const float* below = intensity.ptr<float>(v + 1);
        float* gx = level.gradX.ptr<float>(v);
        float* gy = level.gradY.ptr<float>(v);
        for (int u = 1; u + 1 < intensity.cols; ++u) {
            gx[u] = 0.5f * (row[u + 1] - row[u - 1]);
            gy[u] = 0.5f * (below[u] - above[u]);
        }
    }
    return level;
}

} // namespace

std::vector<IntensityLevel> intensityPyramid(const cv::Mat& rgb, int width, int levels)
{
    std::vector<IntensityLevel> pyramid;
    if (rgb.empty() || rgb.type() != CV_8UC3) return pyramid;
    cv::Mat grey, intensity;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    grey.convertTo(intensity, CV_32FC1, 1.0 / 255.0);
    while (width > 0 && intensity.cols > width) intensity = halveIntensity(intensity);
    return intensityPyramidOf(intensity, levels);
}

std::vector<IntensityLevel> intensityPyramidOf(const cv::Mat& intensity, int levels)
{
    std::vector<IntensityLevel> pyramid;
    cv::Mat level = intensity;
    for (int l = 0; l < levels; ++l) {
        if (l > 0) level = halveIntensity(level);
        pyramid.push_back(withGradients(level));
    }
    return pyramid;
}

cv::Mat intensityBytes(const IntensityLevel& level)
{
    cv::Mat bytes;
    level.intensity.convertTo(bytes, CV_8UC1, 255.0);
    return bytes;
}

} // namespace vdbpaint::internal
