#include "vdbpaint/sample/SensorNoise.h"

#include <cmath>

namespace vdbpaint::sample {

namespace {

constexpr double kMaxIncidenceDeg = 80.0;
constexpr double kEdgeRelativeJump = 0.05;
constexpr double kEdgeDropoutProbability = 0.5;
constexpr double kMinRange = 0.3, kMaxRange = 5.0;

bool nextToDepthEdge(const cv::Mat& clean, int u, int v)
{
    const float z = clean.at<float>(v, u);
    const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= clean.cols || vv >= clean.rows) continue;
        const float zn = clean.at<float>(vv, uu);
        if (zn <= 0 || std::abs(zn - z) > kEdgeRelativeJump * z) return true;
    }
    return false;
}

} // namespace

double kinectAxialSigma(double z)
{
    return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
}

void applySensorNoise(cv::Mat& depth, const cv::Mat& cleanDepth, const cv::Mat& incidenceCos, std::mt19937_64& rng)
{
    const double minCos = std::cos(kMaxIncidenceDeg * M_PI / 180.0);
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int v = 0; v < depth.rows; ++v) {
        float* row = depth.ptr<float>(v);
        const float* cosRow = incidenceCos.ptr<float>(v);
        for (int u = 0; u < depth.cols; ++u) {
            const double z = row[u];
            if (z <= 0) continue;
            double measured = z + kinectAxialSigma(z) * gauss(rng);
            if (cosRow[u] < minCos) measured = 0;
            if (nextToDepthEdge(cleanDepth, u, v) && uniform(rng) < kEdgeDropoutProbability) measured = 0;
            measured = std::round(measured * 1000.0) / 1000.0;
            row[u] = (measured >= kMinRange && measured <= kMaxRange) ? float(measured) : 0.0f;
        }
    }
}

} // namespace vdbpaint::sample
