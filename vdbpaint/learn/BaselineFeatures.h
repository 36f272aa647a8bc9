#pragma once
/// @file BaselineFeatures.h
/// @brief The simpler features the paper compares the VOP against (Table III), in the volume.
///
/// Each is a VoxelFeatures with the VOP's interface and layout: pairable() values of its own kind,
/// then the normal-up angle (radians) and the height above the floor (metres), exactly as the VOP
/// computes them (the paper's split functions on orientation and height are not part of the
/// comparison), so the forest's schema {dimension(), pairable()} applies unchanged. Invalid values
/// (unobserved voxels: inactive in "sdf" or weight <= 0) are quiet NaN. Neighbourhood: the VOP's,
/// 13 cm across (offsets within +-6.5 cm of the voxel centre). Sampling: nearest voxel. The random
/// layouts (boxes, offsets) are drawn once from std::mt19937 with @c seed, mapped to ranges without
/// the standard distributions (whose output differs between standard libraries): the same
/// features everywhere.
///
/// - BoxColourDifference (Shotton et al. 2006, "difference of mean colour of two boxes"): an RGB
///   patch (patchSize^2 pixels, pixelSize apart) on the voxel's tangent plane in the VOP's initial
///   frame (x from the grid axis least aligned with the normal; *not* turned to the dominant
///   gradient: like the 2D original, not invariant to in-plane rotation), and @c pairs fixed random
///   pairs of boxes (sides 1..maxBoxSide pixels) and a channel each: value = mean of the channel
///   over box A's valid pixels - mean over box B's (NaN when either box has none), by an integral
///   image of the patch.
/// - ColourProbe (the paper's colour probe, "similar to the depth probe, but in the RGB image"):
///   RGB (0..1) of the voxel at @c probes fixed random offsets in the grid axes (world-axis,
///   uniform in a cube of side @c extent); 3 values per probe, probe-major.
/// - DepthProbe (Shotton et al. 2011 depth probes, in the volume): the sdf (metres) of the voxel at
///   @c probes fixed random offsets (world-axis cube of side @c extent). The forest's pairwise
///   differences of two probes are the depth-difference features of the original; the metric
///   offsets make the depth normalisation of the image version unnecessary.
/// Probes are not rotation invariant (the 2D originals are not either).

#include "vdbpaint/learn/VoxelOrientedPatch.h"

#include <array>
#include <cstdint>

namespace vdbpaint {

struct BoxPairParams {
    int pairs = 256;           ///< box pairs = pairable values (>= 1)
    int patchSize = 13;        ///< pixels along a side of the tangent patch, 3..31
    double pixelSize = 0.01;   ///< metres per pixel (> 0)
    int maxBoxSide = 6;        ///< largest box side, pixels (1..patchSize)
    uint32_t seed = 1;
};

class BoxColourDifference : public VoxelFeatures {
public:
    /// @throw InputError for parameters out of range or a bad scene transform.
    BoxColourDifference(const Scene& scene, const SceneFrame& frame, BoxPairParams params = {});
    int dimension() const override { return mParams.pairs + 2; }
    int pairable() const override { return mParams.pairs; }
    std::string name() const override { return "box_pairs"; }

    struct Box {
        int col0, row0, col1, row1; ///< pixels, inclusive-exclusive: [col0, col1) x [row0, row1)
    };
    struct Pair {
        Box a, b;
        int channel; ///< 0 R, 1 G, 2 B
    };
    const std::vector<Pair>& layout() const { return mPairs; }

protected:
    void leafFeatures(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const override;

private:
    BoxPairParams mParams;
    std::vector<Pair> mPairs;
    std::vector<float> mU, mV; ///< per pixel offsets, index units
};

struct ProbeParams {
    int probes = 169;      ///< offsets (>= 1)
    double extent = 0.13;  ///< side of the cube the offsets are drawn from, metres (> 0)
    uint32_t seed = 1;
};

/// Base of the two probe features: fixed random voxel offsets.
class ProbeFeatures : public VoxelFeatures {
public:
    /// The offsets, voxels, in the grid axes.
    const std::vector<openvdb::Coord>& offsetsVoxels() const { return mOffsets; }

protected:
    ProbeFeatures(const Scene& scene, const SceneFrame& frame, const ProbeParams& params, internal::ChannelKind kind);
    /// Writes channels [0, channels) of the probes of each voxel, then the geometry.
    void probe(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows, int channels) const;

    ProbeParams mParams;
    std::vector<openvdb::Coord> mOffsets;
};

class ColourProbe : public ProbeFeatures {
public:
    ColourProbe(const Scene& scene, const SceneFrame& frame, ProbeParams params = {});
    int dimension() const override { return pairable() + 2; }
    int pairable() const override { return 3 * mParams.probes; }
    std::string name() const override { return "colour_probe"; }

protected:
    void leafFeatures(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const override;
};

class DepthProbe : public ProbeFeatures {
public:
    DepthProbe(const Scene& scene, const SceneFrame& frame, ProbeParams params = {});
    int dimension() const override { return pairable() + 2; }
    int pairable() const override { return mParams.probes; }
    std::string name() const override { return "depth_probe"; }

protected:
    void leafFeatures(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const override;
};

} // namespace vdbpaint
