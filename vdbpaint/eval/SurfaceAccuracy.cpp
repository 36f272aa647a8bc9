#include "vdbpaint/eval/SurfaceAccuracy.h"

#include "vdbpaint/scene/ZeroCrossing.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace vdbpaint {

namespace internal {

double median(std::vector<float> v)
{
    if (v.empty()) return 0.0;
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

} // namespace internal

SurfaceAccuracyMeter::SurfaceAccuracyMeter(const openvdb::FloatGrid& distance, double minDepth, double maxDepth,
                                           int pixelStride, const openvdb::FloatGrid* reference)
    : mGrid(distance), mReference(reference), mMinDepth(minDepth), mMaxDepth(maxDepth), mStride(std::max(1, pixelStride))
{
}

void SurfaceAccuracyMeter::addFrame(const RgbdFrame& frame)
{
    struct Local {
        size_t points = 0;
        std::vector<float> values, shifts;
    };
    tbb::enumerable_thread_specific<Local> locals;
    const Intrinsics& k = frame.intrinsics;
    const int rows = (frame.depth.rows + mStride - 1) / mStride;
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 4), [&](const tbb::blocked_range<int>& range) {
        Local& local = locals.local();
        const auto acc = mGrid.getConstAccessor();
        const auto ref = (mReference ? *mReference : mGrid).getConstAccessor();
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
                if (!cornersActive(acc, index)) continue;
                local.values.push_back(std::abs(openvdb::tools::BoxSampler::sample(acc, index)));
                if (!mReference) continue;
                const std::optional<openvdb::Vec3d> onReference = ontoZeroCrossing(ref, index);
                if (onReference && cornersActive(acc, *onReference))
                    local.shifts.push_back(std::abs(openvdb::tools::BoxSampler::sample(acc, *onReference)));
            }
        }
    });
    for (Local& local : locals) {
        mPoints += local.points;
        mAbsDistances.insert(mAbsDistances.end(), local.values.begin(), local.values.end());
        mCrossingShifts.insert(mCrossingShifts.end(), local.shifts.begin(), local.shifts.end());
    }
}

SurfaceAccuracy SurfaceAccuracyMeter::result() const
{
    SurfaceAccuracy r;
    r.points = mPoints;
    r.inBand = mAbsDistances.size();
    r.withinOneCm = static_cast<size_t>(std::count_if(mAbsDistances.begin(), mAbsDistances.end(), [](float d) { return d <= 0.01f; }));
    r.crossingPoints = mCrossingShifts.size();
    r.medianCrossingShift = internal::median(mCrossingShifts);
    if (mAbsDistances.empty()) return r;
    r.medianAbsDistance = internal::median(mAbsDistances);
    r.meanAbsDistance = std::accumulate(mAbsDistances.begin(), mAbsDistances.end(), 0.0) / double(mAbsDistances.size());
    return r;
}

} // namespace vdbpaint
