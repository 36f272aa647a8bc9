#pragma once
/// @file SurfaceAccuracy.h
/// @brief How well a fused volume agrees with the depth it was made from.
///
/// Every valid depth pixel (on a grid of @c pixelStride, within the depth range) is
/// back-projected to a world point with the frame's pose; the signed distance grid is sampled
/// there with trilinear interpolation. A point is "in the band" when the 8 voxels around it are
/// active. The figure of merit is the median |distance| over in-band points (metres) and the
/// fraction of points in the band. This is the measure issue 2 states its targets in.

#include "vdbpaint/io/RgbdFrame.h"

#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace vdbpaint {

struct SurfaceAccuracy {
    size_t points = 0;              ///< back-projected depth points
    size_t inBand = 0;              ///< of which the 8 surrounding voxels are active
    double medianAbsDistance = 0;   ///< metres, over in-band points
    double meanAbsDistance = 0;     ///< metres, over in-band points
    double inBandFraction() const { return points ? double(inBand) / double(points) : 0.0; }
};

/// Accumulates points frame by frame (TBB-parallel over rows), then summarises.
class SurfaceAccuracyMeter {
public:
    SurfaceAccuracyMeter(const openvdb::FloatGrid& distance, double minDepth, double maxDepth, int pixelStride = 1);
    void addFrame(const RgbdFrame& frame);
    SurfaceAccuracy result() const;

private:
    const openvdb::FloatGrid& mGrid;
    double mMinDepth, mMaxDepth;
    int mStride;
    size_t mPoints = 0;
    std::vector<float> mAbsDistances;
};

} // namespace vdbpaint
