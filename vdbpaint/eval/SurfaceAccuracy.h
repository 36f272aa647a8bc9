#pragma once
/// @file SurfaceAccuracy.h
/// @brief How well a fused volume agrees with the depth it was made from.
///
/// Every valid depth pixel (on a grid of @c pixelStride, within the depth range) is
/// back-projected to a world point with the frame's pose; the signed distance grid is sampled
/// there with trilinear interpolation. A point is "in the band" when the 8 voxels around it are
/// active. The figures of merit are the median |distance| over in-band points (metres), the
/// fraction of points in the band and the fraction within 1 cm. This is the measure issue 2
/// states its targets in.
///
/// The sampled value is a distance only where the grid is a distance field (|grad| = 1): a fused
/// TSDF's ramp is flatter where views disagree (docs/performance.md), so its values are smaller
/// than the distances. With a @c reference grid the meter also measures how far the
/// grid's zero crossing lies from the reference's: each in-band point is moved onto the
/// reference's zero crossing (Newton steps on its trilinear interpolation) and the grid is
/// sampled there; for a distance field that value is the distance between the two crossings.

#include "vdbpaint/io/RgbdFrame.h"

#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace vdbpaint {

struct SurfaceAccuracy {
    size_t points = 0;              ///< back-projected depth points
    size_t inBand = 0;              ///< of which the 8 surrounding voxels are active
    size_t withinOneCm = 0;         ///< of which |distance| <= 1 cm
    double medianAbsDistance = 0;   ///< metres, over in-band points
    double meanAbsDistance = 0;     ///< metres, over in-band points
    size_t crossingPoints = 0;      ///< in-band points moved onto the reference's crossing (0 without a reference)
    double medianCrossingShift = 0; ///< metres: median |grid| there
    double inBandFraction() const { return points ? double(inBand) / double(points) : 0.0; }
    double withinOneCmFraction() const { return points ? double(withinOneCm) / double(points) : 0.0; }
};

/// Accumulates points frame by frame (TBB-parallel over rows), then summarises.
class SurfaceAccuracyMeter {
public:
    /// @param reference if given, a grid on the same transform whose zero crossing @a distance's
    ///        is compared with (the fused sdf, for the exported surface)
    SurfaceAccuracyMeter(const openvdb::FloatGrid& distance, double minDepth, double maxDepth, int pixelStride = 1,
                         const openvdb::FloatGrid* reference = nullptr);
    void addFrame(const RgbdFrame& frame);
    SurfaceAccuracy result() const;

private:
    const openvdb::FloatGrid& mGrid;
    const openvdb::FloatGrid* mReference;
    double mMinDepth, mMaxDepth;
    int mStride;
    size_t mPoints = 0;
    std::vector<float> mAbsDistances, mCrossingShifts;
};

} // namespace vdbpaint
