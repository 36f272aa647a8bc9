#pragma once
/// @file MeanFieldSolver.h
/// @brief Dynamic mean-field inference of the CRF of paper section 5 over a Scene's band voxels.
///
/// @code
/// MeanFieldSolver solver(scene, MeanFieldParams{});
/// paintUserLabels(scene, 3, 0.05, stroke);   // user labels (eq. 6)
/// solver.markDirty(edit.bounds());            // their neighbourhood must be revisited
/// while (solver.step().changedLabels > 0) {}  // or step(region) a few times per rendered frame
/// solver.writeLabels();                       // scene.label = argmax Q (eq. 13)
/// @endcode
///
/// Model. The variables are the band voxels (active sdf voxels with |sdf| < truncation). Potts
/// pairwise costs (eq. 3) with the edge-sensitive weight of eq. (4),
///   lambda_ij = theta_p exp(-|p_i - p_j|^2 / 2 sigma_p^2) + theta_a exp(-|a_i - a_j|^2 / 2 sigma_a^2)
///             + theta_n exp(-|n_i - n_j|^2 / 2 sigma_n^2),
/// over the band neighbours j within @c radius (p: position in metres, a: RGB 0..1, n: unit normal
/// from the sdf gradient). The paper writes the kernels without bandwidths; they are made explicit
/// here. Since the Potts message sum_j lambda_ij (1 - Q_j(l)) differs from -sum_j lambda_ij Q_j(l)
/// by a term equal for every l, the update (eq. 10-12) is
///   Q_i(l) ~ exp(-phi_i(l) + (1/N_i) sum_j lambda_ij Q_j(l)),
/// with N_i the number of band voxels the stencil finds around i: the paper's sum made an average,
/// so the thetas mean the same at any voxel size and band thickness, and the sampled stencil of
/// the fast solver estimates the same quantity as the full one. theta is then the energy of a
/// neighbourhood entirely in agreement.
///
/// One deviation from the paper: the background class (id 0) takes part in the unaries only, not
/// in the pairwise sums. With background in the Potts sums, the unlabelled voxels, all leaning to
/// background by eq. (5), reinforce each other and a stroke cannot spread. Without it, background
/// means "nothing known", and a class spreads wherever its edge-weighted support exceeds
/// theta_bg: across similar colours and normals, not across edges, where lambda is small.
///
/// Solvers. Both visit the neighbourhood ball; the reference visits every voxel in it, the fast
/// one a fixed sample of @c fastStencilSize offsets: the 6 face neighbours and symmetric pairs of
/// the rest, chosen so that the sample is as isotropic as the ball (for every direction, the
/// share of offsets beyond each distance along it is the ball's), so its average estimates the
/// full one and label fronts advance as fast in every direction as the reference's. (A regular
/// lattice of every s-th voxel would split the band into s^3 sub-grids that never exchange
/// labels.) lambda_ij depends on positions, colours and normals only, so refresh() computes it
/// once per voxel and stencil offset and caches it in 8 bits (1 + round(254 lambda / lambda_max);
/// 0 = no band neighbour there): an iteration then reads one byte per neighbour instead of its
/// colour and normal and two kernel evaluations. The cache costs one byte per stencil offset per
/// band voxel (40 B fast, 122 B reference at the defaults), solver memory only, never saved.
///
/// Messages. A step copies each leaf's Q and its neighbours' within the stencil's reach into a
/// padded block (so every offset is one fixed index step), then sums each voxel's messages with
/// one of two kernels that give the same integers, hence the same Q: an AVX-512 one (on CPUs with
/// AVX-512 BW, for up to 128 offsets: 8 offsets per vector, one pass per class present) and a
/// portable loop (runs of equal neighbours). @c vectorised = false forces the portable one.
///
/// Dynamics (section 5.2). Q lives in scene.labelQ (ClassDistribution packing) and persists
/// between calls and sessions. A step is one sequential (Gauss-Seidel) sweep, as in classic
/// mean-field, made parallel by colouring blocks of leaves: blocks whose coordinates agree modulo
/// 2 cannot see each other, so they update in place concurrently, deterministically; leaves and
/// voxels are swept forwards on even steps and backwards on odd ones. (A Jacobi, ping-pong,
/// iteration would move a label front by at most the stencil's reach per step.) Adaptive
/// scheduling: a leaf is recomputed only if it or a leaf within reach changed in the previous
/// step, or was marked dirty (exact: otherwise its inputs are unchanged); within leaves that are
/// not dirty, voxels whose top probability is at least @c confidence are skipped (the paper's
/// heuristic). step(region) restricts a step to the leaves meeting an index-space box (a stroke's
/// neighbourhood, a view frustum's bounds).
///
/// Segments (optional, @c thetaSegment > 0): a band voxel of a surface segment (scene.segment,
/// segment/SurfaceSegmentation.h) gains theta_s times the mean Q of its segment's band voxels for
/// each non-background class, the mean-field message of a Potts potential over the segment (see
/// internal/SegmentSupport.h): labels fill the segments they reach and stop at their borders.

#include "vdbpaint/label/GeodesicLabels.h"
#include "vdbpaint/label/Unary.h"
#include "vdbpaint/scene/Scene.h"
#include "vdbpaint/segment/SurfaceSegmentation.h"

#include <memory>
#include <unordered_map>
#include <vector>

namespace vdbpaint {

namespace internal {
struct BandLeaf;
struct StencilOffset;
struct StepInputs;
class SegmentSupports;
} // namespace internal

enum class MeanFieldMethod { Reference, Fast };

struct MeanFieldParams {
    MeanFieldMethod method = MeanFieldMethod::Fast;
    double radius = 0.06;       ///< metres; neighbourhood radius (the paper: 6 cm)
    double thetaP = 1.0;        ///< weight of the position kernel
    double thetaA = 8.0;        ///< weight of the appearance (colour) kernel
    double thetaN = 8.0;        ///< weight of the normal kernel
    double sigmaP = 0.03;       ///< metres
    double sigmaA = 0.25;       ///< RGB units (0..1)
    double sigmaN = 0.3;        ///< unit-normal difference
    double thetaBackground = 0.05;///< eq. (5): cost of a non-background class where nothing is known
    double confidence = 0.99;   ///< skip voxels at least this sure (adaptive scheduling); > 1 disables
    int fastStencilSize = 40;   ///< Fast: number of stencil offsets (>= 6); more: closer to the reference, slower
    double tolerance = 0.02;    ///< converged when no label changes and no Q_i(l) moves by more
    bool vectorised = true;     ///< AVX-512 messages where the CPU has them; the results are identical either way
    /// Weight of the segment-consistency term (see below); 0 disables it. When it is on and the
    /// scene has no segment grid, the solver makes one with @c segmentation.
    double thetaSegment = 0.0;
    SegmentationParams segmentation;
    /// Cost of leaving the geodesic prior's class (label/GeodesicLabels.h: each surface voxel's
    /// cheapest user label along the surface), a unary below every other source; 0 disables it.
    double thetaGeodesic = 0.0;
    GeodesicParams geodesic;
};

struct MeanFieldStepStats {
    size_t leavesVisited = 0;
    size_t voxelsUpdated = 0;
    size_t changedLabels = 0;  ///< voxels whose MPM label (eq. 13) changed in this step
    float largestChange = 0.0f; ///< largest change of any Q_i(l) in this step
};

class MeanFieldSolver {
public:
    /// Builds the band, the normals and (where missing) Q from the unaries.
    /// @throw InputError for inconsistent parameters.
    MeanFieldSolver(Scene& scene, const MeanFieldParams& params);
    ~MeanFieldSolver();

    /// Re-reads the scene after fusion or import changed it: band topology (new voxels start from
    /// their unary), colours and normals. Marks changed leaves dirty.
    void refresh();
    /// Adds a unary source (eq. 7-9); later sources override earlier ones. Marks all leaves dirty.
    void addUnarySource(std::shared_ptr<const UnarySource> source);
    /// Puts @a source in the place of @a previous (appends it when @a previous is not a source), e.g.
    /// a newer forest prediction in place of the last. Marks all leaves dirty.
    void replaceUnarySource(const UnarySource* previous, std::shared_ptr<const UnarySource> source);
    /// The voxels in @a box (index space), dilated by the radius, are revisited at the next step.
    void markDirty(const openvdb::CoordBBox& box);
    /// Forgets Q wherever its MPM class is in @a classes (they start again from their unaries).
    /// Propagated labels support themselves, so when user labels of a class are erased or undone
    /// its propagated region must be re-grown from the strokes that remain.
    void forgetClasses(const std::vector<int>& classes);
    /// The user labels changed: the geodesic prior (thetaGeodesic > 0) is made again from them
    /// before the next step.
    void noteUserLabelsChanged() { mGeodesicStale = true; }
    /// The surface graph of the geodesic prior (params.geodesic), made on first use and again after
    /// refresh(); the guided user's suggestions share it. @throw InputError as checkGeodesicParams.
    const GeodesicPartition& geodesicPartition();

    /// One iteration over the scheduled leaves.
    MeanFieldStepStats step();
    /// One iteration restricted to the scheduled leaves meeting @a region (index space).
    MeanFieldStepStats step(const openvdb::CoordBBox& region);

    /// scene.label := MPM labels (eq. 13) of the band voxels (0 where nothing is listed).
    void writeLabels();

    size_t bandVoxelCount() const;
    /// Whether steps sum the messages with the AVX-512 kernel (params().vectorised, a CPU with
    /// AVX-512 BW and at most 128 stencil offsets); the portable loop otherwise. Same results.
    bool vectorisedMessages() const;
    /// Number of stencil offsets of the chosen method.
    size_t stencilSize() const;
    /// Bytes per band voxel of Q (scene.labelQ).
    double qBytesPerVoxel() const;
    /// Bytes per band voxel of the solver's cache of pairwise weights (one byte per stencil offset).
    double edgeBytesPerVoxel() const;
    const MeanFieldParams& params() const { return mParams; }

private:
    MeanFieldStepStats run(const openvdb::CoordBBox* region);
    /// What the leaf sweeps of a step read (see internal::sweep).
    internal::StepInputs stepInputs() const;
    /// Calls visit(tableIndex, bandLeaf) for the band leaves (with colours and normals) within reach
    /// of mLeaves[leaf]; tableIndex numbers the (2 reach + 1)^3 leaf positions, centre = itself.
    template<typename Visit>
    void forEachNeighbourLeaf(size_t leaf, Visit&& visit) const;
    /// Leaf positions within reach of a leaf, itself included: (2 reach + 1)^3.
    size_t neighbourCells() const { return size_t(2 * mReachLeaves + 1) * size_t(2 * mReachLeaves + 1) * size_t(2 * mReachLeaves + 1); }
    /// A record per leaf of Q, in the tree's order; leaves kept from before keep their flags.
    void rebuildLeaves();
    /// mNeighbourLeaves and mNeighbourQ from the leaf records.
    void buildNeighbourTables();
    /// Recomputes every band voxel's cached lambda_ij (see BandLeaf::edges).
    void buildEdges();
    /// The segment term's supports over the leaf records (none when it is off).
    void linkSegments();

    Scene& mScene;
    MeanFieldParams mParams;
    std::vector<internal::StencilOffset> mStencil;
    /// Per (leaf offset n, stencil offset o): (neighbour-leaf table index << 16) | offset in that leaf.
    std::vector<uint32_t> mHops;
    int mPadding = 0; ///< the stencil's reach in voxels along any axis
    /// Per stencil offset: its index step in a leaf's padded Q block (side leaf dim + 2 mPadding, x-major).
    std::vector<int32_t> mPaddedOffsets;
    float mLambdaMax = 0.0f; ///< theta_p + theta_a + theta_n: the largest possible lambda_ij
    int mReachLeaves = 1; ///< neighbour leaves within reach along each axis
    uint64_t mSweeps = 0; ///< steps run; odd steps sweep voxels backwards
    openvdb::Vec3fGrid::Ptr mNormals;
    std::vector<std::shared_ptr<const UnarySource>> mSources;
    std::vector<internal::BandLeaf> mLeaves;
    std::unordered_map<openvdb::Coord, int32_t> mLeafIndex; ///< leaf origin -> index in mLeaves
    std::vector<int32_t> mNeighbourLeaves; ///< per leaf, its (2 reach + 1)^3 neighbour positions: index in mLeaves, -1 none
    std::vector<const int64_t*> mNeighbourQ; ///< the same positions' Q buffers as steps read them
    std::unique_ptr<internal::SegmentSupports> mSegments;
    std::unique_ptr<GeodesicPartition> mGeodesicPartition; ///< made on first use, dropped by refresh()
    std::shared_ptr<const UnarySource> mGeodesicPrior; ///< first of mSources once made
    bool mGeodesicStale = true;
    void refreshGeodesicPrior();
};

} // namespace vdbpaint
