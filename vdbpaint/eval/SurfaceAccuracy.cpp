#include "vdbpaint/eval/SurfaceAccuracy.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace vdbpaint {

SurfaceAccuracyMeter::SurfaceAccuracyMeter(const openvdb::FloatGrid& distance, double minDepth, double maxDepth,
                                           int pixelStride)
    : mGrid(distance), mMinDepth(minDepth), mMaxDepth(maxDepth), mStride(std::max(1, pixelStride))
{
}

void SurfaceAccuracyMeter::addFrame(const RgbdFrame& frame)
{
    struct Local {
        size_t points = 0;
        std::vector<float> values;
    };
    tbb::enumerable_thread_specific<Local> locals;
    const Intrinsics& k = frame.intrinsics;
    const int rows = (frame.depth.rows + mStride - 1) / mStride;
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 4), [&](const tbb::blocked_range<int>& range) {
        Local& local = locals.local();
        auto acc = mGrid.getConstAccessor();
        for (int row = range.begin(); row < range.end(); ++row) {
            const int v = row * mStride;
            const float* d = frame.depth.ptr<float>(v);
            for (int u = 0; u < frame.depth.cols; u += mStride) {
                const double z = d[u];
                if (!(z >= mMinDepth && z <= mMaxDepth)) continue;
                ++local.points;
                const Eigen::Vector3d pc((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
                const Eigen::Vector3d pw = frame.cameraToWorld * pc;
                const openvdb::Vec3d index = mGrid.transform().worldToIndex(openvdb::Vec3d(pw.x(), pw.y(), pw.z()));
                const openvdb::Coord lo(openvdb::Coord::floor(index));
                bool allActive = true;
                for (int c = 0; c < 8 && allActive; ++c)
                    allActive = acc.isValueOn(lo.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1));
                if (!allActive) continue;
                const float value = openvdb::tools::BoxSampler::sample(acc, index);
                local.values.push_back(std::abs(value));
            }
        }
    });
    for (Local& local : locals) {
        mPoints += local.points;
        mAbsDistances.insert(mAbsDistances.end(), local.values.begin(), local.values.end());
    }
}

SurfaceAccuracy SurfaceAccuracyMeter::result() const
{
    SurfaceAccuracy r;
    r.points = mPoints;
    r.inBand = mAbsDistances.size();
    if (mAbsDistances.empty()) return r;
    std::vector<float> v = mAbsDistances;
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    r.medianAbsDistance = *mid;
    r.meanAbsDistance = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    return r;
}

} // namespace vdbpaint
