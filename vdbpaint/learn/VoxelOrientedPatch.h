#pragma once
/// @file VoxelOrientedPatch.h
/// @brief Per-voxel features for the forest (paper sections 6.2-6.3): voxel-oriented patches
/// (VOP), the angle between the surface normal and up, and the height above the floor.
///
/// @code
/// const SceneFrame frame = estimateSceneFrame(scene);            // or with a given up
/// const VoxelOrientedPatch vop(scene, frame);                     // VopParams{} = the paper's
/// std::vector<float> f(voxels.size() * vop.dimension());
/// vop.compute(voxels, f.data());                                  // row i = features of voxels[i]
/// @endcode
///
/// Feature vector (VoxelOrientedPatch; the baselines of BaselineFeatures.h share the layout of the
/// two trailing values and the meaning of pairable()):
///   [0, r*r*3)   the patch, pixel-major (pixel p = row*r + col, row along the patch y-axis, col
///                along its x-axis), 3 channels per pixel: L (0..100), a' = a/(a+b), b' = b/(a+b)
///                (CIELab, D65, sRGB input; the guard on a+b is below). pairable() = r*r*3.
///   [r*r*3]      angle between the unit surface normal and up, radians in [0, pi]
///                (0: floor-like, pi/2: wall, pi: ceiling-like).
///   [r*r*3 + 1]  signed height of the voxel centre above the floor along up, metres.
/// There is no absolute position in any feature. Invalid values are quiet NaN: patch pixels that
/// meet an unobserved voxel (inactive in "sdf", or weight <= 0: the paper's "empty space"), and the
/// whole patch and the angle when the normal is undefined (sdf slope below 1e-6 metres per metre,
/// e.g. a voxel with no active neighbours); the height is always finite.
///
/// The patch of voxel i (index-space centre c_i): normal n = sdf gradient (central differences;
/// one-sided where one neighbour along an axis is inactive; 0 along an axis where both are) made
/// unit. Initial x-axis: the grid axis least aligned with n (ties: the first of x, y, z),
/// Gram-Schmidt against n; y = n x x (right-handed: x, y, n). Pixel (col, row) lies at
/// c_i + ((col - h) x + (row - h) y) * pixelSize, h = (r-1)/2, on the plane through the voxel
/// centre (the TSDF spreads colour along the rays, so off-surface band voxels see colour too).
/// Sampling: nearest voxel (no interpolation). Orientation as SIFT does, measured on a grid of
/// the same extent with samples no finer than a voxel (orientationPixelSize, default max(pixel,
/// voxel): 7 x 7 at 2 cm voxels, the patch itself at 1 cm; finer nearest-voxel samples only repeat
/// voxels): its L is smoothed (binomial 1 4 6 4 1, sigma = 1 sample, normalised over the valid samples; SIFT, too,
/// takes gradients on a Gaussian-smoothed image, and on nearest-voxel samples an oblique edge is a
/// staircase whose raw gradients snap to 0/45/90 degrees); at every interior sample whose 4
/// neighbours are valid the central-difference gradient (magnitude m, angle t; m below 0.01 L
/// units is ignored as rounding noise) adds m * exp(-d^2 / 2 sigma^2) (d: distance to the centre,
/// sigma = orientationSigma patch pixels) to one of 36 bins, bin k centred on k * 10 degrees; the
/// peak bin (first on ties; none when the histogram is empty: angle 0) is refined by a parabola
/// through it and its two neighbours; the patch is then sampled (all three channels) with the
/// x-axis turned by that angle about n, so that the dominant gradient points along +x. Angle and
/// magnitude come from polynomials (atan2 error < 3e-4 rad), not std::atan2/sqrt. The L channels
/// of a patch and of the same pattern turned in-plane by a multiple of 90 degrees agree exactly;
/// by other angles they agree only approximately (the nearest-voxel staircase, peak picking).
///
/// Colour: the "color" grid's RGB (clamped to 0..1) is converted once per voxel, in the
/// constructor (and refresh()), with OpenCV's cvtColor(COLOR_RGB2Lab) on float data (sRGB gamma,
/// D65 white: white = L 100, a = b = 0), one call per 8^3 leaf; the three channels are kept in a
/// private Vec3f tree of the sdf's topology, invalid voxels as NaN, so a pixel is one load.
/// Guard on a/(a+b): a and b may be negative and a+b ~ 0 for greys, so with s = a + b,
/// d = s if |s| >= labEpsilon else (s >= 0 ? labEpsilon : -labEpsilon), and a' = a/d, b' = b/d,
/// each clamped to [-ratioClamp, ratioClamp] (greys then map to small values instead of noise
/// amplified to infinity).
///
/// Threads and caching: compute() groups the voxels by 8^3 leaf (sorting when the input is not
/// already in runs of the same leaf) and processes the leaves in a TBB parallel_for; each leaf
/// first builds a table of the neighbouring leaves' buffers (channels, sdf values and masks)
/// within the patch's reach, so the per-pixel work is arithmetic, a table lookup and a load; no
/// shared accessor. Results do not depend on the order of the input or on the number of threads.
/// The loops are written to vectorise; on x86-64 Linux with GCC the hot functions are also
/// compiled for AVX2 (function multi-versioning, picked at load time; no FMA, so the results are
/// the same bit for bit).
///
/// The object is a snapshot of the scene: after the scene's grids change call refresh() (not
/// concurrently with compute()). compute() and computeLeaf() are const and may run concurrently.

#include "vdbpaint/learn/GeometricContext.h"
#include "vdbpaint/learn/SceneFrame.h"
#include "vdbpaint/learn/StreamingForest.h"
#include "vdbpaint/scene/Scene.h"

#include <openvdb/openvdb.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace vdbpaint {

/// CIELab of an RGB colour (0..1, sRGB) by OpenCV (L 0..100, a and b about -128..127).
Eigen::Vector3f rgbToLab(const Eigen::Vector3f& rgb);

/// The guard on a/(a+b) (see the file comment).
struct LabRatioGuard {
    float labEpsilon = 1.0f;  ///< Lab units: |a+b| below this is replaced by +-labEpsilon
    float ratioClamp = 10.0f; ///< a' and b' are clamped to [-ratioClamp, ratioClamp]
};

/// The VOP channels (L, a', b') of a Lab colour.
Eigen::Vector3f vopChannels(const Eigen::Vector3f& lab, const LabRatioGuard& guard = {});

/// Defaults: a patch of the paper's extent (12 cm) sampled at 2 cm, the voxel size of the scans
/// it was measured on (finer pixels only repeat voxels: same accuracy, 4x the memory and time;
/// docs/learning.md), with the geometric context. paperVopParams(): the paper's 13 x 13 of 1 cm.
struct VopParams {
    int patchSize = 7;             ///< r: pixels along a side, odd, 3..31
    double pixelSize = 0.02;       ///< metres per pixel (> 0); the patch spans (r-1) * pixelSize
    double orientationSigma = 6.0; ///< patch pixels (> 0): Gaussian weight of the orientation histogram
    /// metres between the samples the orientation is measured on (same extent as the patch);
    /// 0: max(pixelSize, voxel size) (finer nearest-voxel samples only repeat voxels)
    double orientationPixelSize = 0.0;
    bool refineOrientation = true; ///< parabolic refinement of the peak bin (else the bin centre)
    LabRatioGuard guard;
    /// Append the GeometricContext values (local shape, footprint) after the height.
    bool geometricContext = true;
    /// Its shape blocks, leaves per side (GeometricContextParams::blockLeaves).
    std::vector<int> contextBlocks = GeometricContextParams{}.blockLeaves;
};

/// The paper's patch: 13 x 13 pixels of 1 cm, no geometric context.
VopParams paperVopParams();

/// The text a forest keeps of the features it was trained on: "vop patch=R pixel=M context=C",
/// C = 0 without the geometric context, else its block sizes joined by commas ("1", "1,3,5").
std::string vopLayout(const VopParams& params);
/// The parameters of a vopLayout() text; an empty text is a forest from before layouts were kept
/// (paperVopParams()). @throw InputError for any other text.
VopParams vopParamsFromLayout(const std::string& layout);

namespace internal {

/// The leaf geometry the features use (every grid of a scene has leaves of this size).
using FeatureLeaf = openvdb::FloatTree::LeafNodeType;
using FeatureLeafMask = FeatureLeaf::NodeMaskType;

/// The buffers of the leaves around one leaf, for the per-voxel kernels. Table index of the
/// leaf containing local voxel l = (lx, ly, lz) (relative to tableOrigin, 0 <= l < DIM * side):
/// the leaf coordinates l >> LOG2DIM packed with @a shift bits each, x highest; missing leaves
/// point to shared buffers of NaN channels / inactive sdf.
struct LeafNeighbourhood {
    openvdb::Coord origin;      ///< of the centre leaf
    openvdb::Coord tableOrigin; ///< origin - DIM * reachLeaves
    int reachLeaves = 1, side = 3, shift = 2;
    std::vector<const openvdb::Vec3f*> channels;
    std::vector<const float*> sdf;
    std::vector<const FeatureLeafMask*> sdfMask;

    int index(int lx, int ly, int lz) const
    {
        constexpr int log2 = int(FeatureLeaf::LOG2DIM);
        return ((lx >> log2) << (2 * shift)) | ((ly >> log2) << shift) | (lz >> log2);
    }
    /// The offset in its leaf of local voxel (lx, ly, lz).
    /// FeatureLeaf::coordToOffset's arithmetic, kept on ints for the hot loop of locateFixed
    /// (docs/performance.md, Features).
    static int offset(int lx, int ly, int lz)
    {
        constexpr int log2 = int(FeatureLeaf::LOG2DIM), mask = int(FeatureLeaf::DIM) - 1;
        return ((lx & mask) << (2 * log2)) | ((ly & mask) << log2) | (lz & mask);
    }
    /// The local coordinates of the voxel at leaf offset @a offset of the centre leaf.
    openvdb::Coord centreVoxel(int offset) const
    {
        return openvdb::Coord(int(FeatureLeaf::DIM) * reachLeaves) + FeatureLeaf::offsetToLocalCoord(openvdb::Index(offset));
    }
};

/// The unit vectors x, y = n x x of the initial patch frame of unit normal @a n: x from the grid
/// axis least aligned with n (first of x, y, z on ties), Gram-Schmidt.
void initialPatchAxes(const Eigen::Vector3f& n, Eigen::Vector3f& x, Eigen::Vector3f& y);

/// Table cells and leaf offsets of the voxels nearest to the @a count points
/// c + u[p] ax + v[p] ay (local index coordinates of @a nb, clamped to the table).
void locateOnPlane(const LeafNeighbourhood& nb, const Eigen::Vector3f& c, const Eigen::Vector3f& ax, const Eigen::Vector3f& ay,
                   const float* u, const float* v, int count, int* cell, int* off);

/// The local index coordinates (in @a nb) of the voxel at leaf offset @a offset of its centre leaf.
inline Eigen::Vector3f localCentre(const LeafNeighbourhood& nb, int offset)
{
    const openvdb::Coord c = nb.centreVoxel(offset);
    return {float(c.x()), float(c.y()), float(c.z())};
}

/// What the channel tree stores per voxel.
enum class ChannelKind {
    VopLab, ///< L, a', b'
    Rgb,    ///< R, G, B (0..1)
    Sdf     ///< sdf (metres), 0, 0
};

} // namespace internal

/// Common base of per-voxel feature extractors: a private channel tree (one Vec3f per active sdf
/// voxel, NaN where unobserved), the leaf grouping, the threads, the normal and the two geometric
/// features. Derived classes implement leafFeatures().
class VoxelFeatures {
public:
    virtual ~VoxelFeatures();
    VoxelFeatures(const VoxelFeatures&) = delete;
    VoxelFeatures& operator=(const VoxelFeatures&) = delete;

    /// Floats per voxel.
    virtual int dimension() const = 0;
    /// The first pairable() values may be combined in pairs by the forest (same kind of value).
    virtual int pairable() const = 0;
    /// The last grouped() values form one family of split candidates (FeatureSchema::grouped).
    virtual int grouped() const { return 0; }
    /// The forest schema of these features.
    FeatureSchema schema() const { return {dimension(), pairable(), grouped()}; }
    /// A short name ("vop", "box_pairs", ...).
    virtual std::string name() const = 0;

    /// Features of @a voxels (index coordinates, any order, duplicates allowed): @a out receives
    /// voxels.size() rows of dimension() floats, row i for voxels[i]. TBB-parallel, deterministic.
    void compute(const std::vector<openvdb::Coord>& voxels, float* out) const;
    /// Features of every band voxel (active sdf, |sdf| < truncation) of the 8^3 leaf at @a origin
    /// (rounded down to a leaf origin): @a offsets gets their leaf offsets (ascending,
    /// LeafNodeType::coordToOffset), @a out offsets.size() rows. Single-threaded: meant
    /// for leaf-parallel callers. A leaf without band voxels gives empty vectors.
    void computeLeaf(const openvdb::Coord& origin, std::vector<int>& offsets, std::vector<float>& out) const;

    /// Rebuilds the channel tree from the scene's current grids (TBB-parallel). A
    /// VoxelOrientedPatch's geometric context stays as it was built: construct a new one after
    /// the surface has changed much.
    void refresh();

    const Scene& scene() const { return mScene; }
    const SceneFrame& frame() const { return mFrame; }
    /// Voxels (index units) beyond the centre that a feature may read, along any axis.
    int reachVoxels() const { return mReachVoxels; }

protected:
    /// @param reachMetres the farthest a feature samples from the voxel centre, metres.
    /// @throw InputError when the scene's transform is not linear with a uniform scale, or
    /// frame.up is not unit length.
    VoxelFeatures(const Scene& scene, const SceneFrame& frame, double reachMetres, internal::ChannelKind kind,
                  const LabRatioGuard& guard = {});

    /// Features of @a count voxels of the leaf of @a nb (leaf offsets @a offsets), row j to @a rows[j].
    virtual void leafFeatures(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const = 0;

    /// Unit normal (index space = world axes) of the voxel at leaf offset @a offset; false (and
    /// @a n untouched) when the gradient is degenerate.
    bool normalAt(const internal::LeafNeighbourhood& nb, int offset, Eigen::Vector3f& n) const;
    /// The geometry every layout ends with, for the voxel at leaf offset @a offset: writes the
    /// angle to up (NaN without a normal) and the height above the floor to @a tail[0..1].
    /// Returns normalAt() (the normal in @a n).
    bool geometry(const internal::LeafNeighbourhood& nb, int offset, Eigen::Vector3f& n, float* tail) const;

private:
    void fillNeighbourhood(const openvdb::Coord& origin, internal::LeafNeighbourhood& nb) const;

    const Scene& mScene;
    SceneFrame mFrame;
    internal::ChannelKind mKind;
    LabRatioGuard mGuard;
    int mReachVoxels, mReachLeaves;
    openvdb::Vec3fTree::Ptr mChannels;
    Eigen::Vector3f mUpIndex;     ///< up in index space, unit
    Eigen::Vector3f mHeightSlope; ///< metres of height per index unit along each axis
    float mHeightOffset;          ///< height of index (0,0,0), metres
};

/// The voxel-oriented patch, the normal-up angle and the height (see the file comment).
class VoxelOrientedPatch : public VoxelFeatures {
public:
    /// @throw InputError for parameters out of range (see VopParams) or a bad scene transform.
    VoxelOrientedPatch(const Scene& scene, const SceneFrame& frame, VopParams params = {});

    int dimension() const override { return pairable() + 2 + (mContext ? mContext->dimension() : 0); }
    int pairable() const override { return mParams.patchSize * mParams.patchSize * 3; }
    int grouped() const override { return mContext ? mContext->dimension() : 0; }
    std::string name() const override { return "vop"; }
    const VopParams& params() const { return mParams; }

protected:
    void leafFeatures(const internal::LeafNeighbourhood& nb, const int* offsets, size_t count, float* const* rows) const override;

private:
    /// The orientation angle (radians) of the patch with initial axes @a x0, @a y0.
    float orientation(const internal::LeafNeighbourhood& nb, const Eigen::Vector3f& centre, const Eigen::Vector3f& x0,
                      const Eigen::Vector3f& y0, void* scratch) const;
    template <int Side>
    float orientationOf(const internal::LeafNeighbourhood& nb, const Eigen::Vector3f& centre, const Eigen::Vector3f& x0,
                        const Eigen::Vector3f& y0, void* scratch) const;
    /// Samples the patch with axes @a x, @a y into @a row (cell, off: scratch of r*r ints).
    void samplePatch(const internal::LeafNeighbourhood& nb, const Eigen::Vector3f& centre, const Eigen::Vector3f& x,
                     const Eigen::Vector3f& y, float* row, int* cell, int* off) const;

    /// The grid the orientation is measured on, padded by 2 pixels each side.
    struct OrientationGrid {
        int side = 0, padWidth = 0;
        std::vector<float> u, v;       ///< per pixel: offsets along x and y, index units
        std::vector<int> padIndex;     ///< per pixel: its index in the padded layout
        std::vector<int> interior;     ///< padded indices of the pixels with a gradient
        std::vector<float> weight;     ///< padded: Gaussian weight (0 off the interior)
        std::vector<float> invWeight;  ///< padded: 1 / binomial weight inside the grid (all valid)
    };

    VopParams mParams;
    std::unique_ptr<GeometricContext> mContext; ///< when params.geometricContext
    std::vector<float> mU, mV; ///< per pixel of the patch: offsets along x and y, index units
    OrientationGrid mOrientation;
};

} // namespace vdbpaint
