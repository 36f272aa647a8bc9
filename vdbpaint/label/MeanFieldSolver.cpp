#include "vdbpaint/label/MeanFieldSolver.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/ClassDistribution.h"

#include <fmt/format.h>
#include <openvdb/tools/GridOperators.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <tuple>
#include <utility>

namespace vdbpaint {

using QLeaf = openvdb::Int64Tree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3fTree::LeafNodeType;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using LabelLeaf = openvdb::Int32Tree::LeafNodeType;

struct MeanFieldSolver::BandLeaf {
    QLeaf* q = nullptr;
    const Vec3Leaf* color = nullptr;
    const Vec3Leaf* normal = nullptr;
    /// Cached pairwise weights: for the k-th band voxel of the leaf (in offset order), the stencil
    /// offsets' encoded lambda_ij at [k * stencil size, (k + 1) * stencil size).
    std::vector<uint8_t> edges;
    int bandCount = 0;
    bool pending = true; ///< its inputs changed since it was last computed
    bool dirty = true;   ///< edited or new: no confidence skipping
};

namespace internal {

constexpr int kLeafDim = 8;
constexpr int kLeafVoxels = kLeafDim * kLeafDim * kLeafDim;
constexpr int kNumClassIds = ClassTable::kMaxId + 1;

inline int leafOffset(int x, int y, int z) { return (x << 6) | (y << 3) | z; }

/// The largest change, in quanta, of any class's probability between two distributions.
inline int largestChange(const ClassDistribution& a, const ClassDistribution& b)
{
    const auto quantaOf = [](const ClassDistribution& d, uint8_t id) {
        for (int s = 0; s < ClassDistribution::kSlots && d.quanta[s]; ++s)
            if (d.classes[s] == id) return int(d.quanta[s]);
        return 0;
    };
    int largest = 0;
    for (int s = 0; s < ClassDistribution::kSlots; ++s) {
        if (a.quanta[s]) largest = std::max(largest, std::abs(a.quanta[s] - quantaOf(b, a.classes[s])));
        if (b.quanta[s]) largest = std::max(largest, std::abs(b.quanta[s] - quantaOf(a, b.classes[s])));
    }
    return largest;
}

/// The fast solver's stencil: the 6 face neighbours and @a pairs pairs +-o of the other @a ball
/// offsets (@a reach: the ball's radius in voxels), chosen so that the sample is as isotropic as
/// the ball. Criterion: for every direction n (a fixed Fibonacci hemisphere) and every distance t
/// along it, the share of stencil offsets with o.n > t should be the ball's share. That share is
/// how much of a neighbourhood a label front at distance t covers, so it sets how fast fronts
/// advance and where two of them meet; a random sample moves them differently in different
/// directions. Greedy selection, then the best swap of each chosen pair until none lowers the
/// squared error. Deterministic; returns indices into @a ball.
std::vector<size_t> isotropicSample(const std::vector<std::array<int, 3>>& ball, int reach, size_t pairs)
{
    constexpr int kDirections = 100, kDistances = 25;
    // below[o * kDirections + d]: how many of the distances t_k = -reach + 2 reach (k + 1/2) / K
    // lie below offset o's projection on direction d (o is beyond t_k for those k).
    std::vector<int> below(ball.size() * kDirections);
    for (int d = 0; d < kDirections; ++d) {
        const float z = (float(d) + 0.5f) / kDirections, r = std::sqrt(1.0f - z * z), phi = float(d) * 2.39996323f; // golden angle
        const float nx = r * std::cos(phi), ny = r * std::sin(phi);
        for (size_t o = 0; o < ball.size(); ++o) {
            const float p = float(ball[o][0]) * nx + float(ball[o][1]) * ny + float(ball[o][2]) * z;
            const float k = (p + float(reach)) * kDistances / (2.0f * float(reach)) - 0.5f;
            below[o * kDirections + size_t(d)] = std::clamp(static_cast<int>(std::floor(k)) + 1, 0, kDistances);
        }
    }
    std::vector<double> target(kDirections * kDistances, 0.0); // the ball's shares
    for (size_t o = 0; o < ball.size(); ++o)
        for (int d = 0; d < kDirections; ++d)
            for (int k = 0; k < below[o * kDirections + size_t(d)]; ++k) target[size_t(d * kDistances + k)] += 1.0 / double(ball.size());

    // Index of every offset in a (2 reach + 1)^3 cube, to find each offset's opposite.
    const int width = 2 * reach + 1;
    const auto cell = [&](int x, int y, int z) { return size_t(((x + reach) * width + y + reach) * width + z + reach); };
    std::vector<size_t> indexOf(size_t(width) * width * width, ball.size());
    for (size_t i = 0; i < ball.size(); ++i) indexOf[cell(ball[i][0], ball[i][1], ball[i][2])] = i;
    std::vector<size_t> faces, candidates, picked;
    std::vector<size_t> opposite(ball.size());
    for (size_t i = 0; i < ball.size(); ++i) {
        const auto& o = ball[i];
        opposite[i] = indexOf[cell(-o[0], -o[1], -o[2])];
        if (std::abs(o[0]) + std::abs(o[1]) + std::abs(o[2]) == 1) faces.push_back(i);
        else if (o > std::array<int, 3>{0, 0, 0}) candidates.push_back(i); // one of each +-pair
    }
    std::vector<int> counts(target.size(), 0);
    const auto add = [&](size_t o, int sign) {
        for (int d = 0; d < kDirections; ++d)
            for (int k = 0, end = below[o * kDirections + size_t(d)]; k < end; ++k) counts[size_t(d * kDistances + k)] += sign;
    };
    for (const size_t f : faces) add(f, 1);
    std::vector<bool> taken(ball.size(), false);
    // prefix[d * (K + 1) + k]: sum over j < k of the residual counts / n - target at direction d.
    std::vector<double> prefix(kDirections * (kDistances + 1));
    double n = 1.0, error = 0.0;
    const auto setSize = [&](size_t size) {
        n = double(size);
        error = 0.0;
        for (int d = 0; d < kDirections; ++d) {
            double sum = 0.0;
            prefix[size_t(d * (kDistances + 1))] = 0.0;
            for (int k = 0; k < kDistances; ++k) {
                const double r = counts[size_t(d * kDistances + k)] / n - target[size_t(d * kDistances + k)];
                error += r * r;
                prefix[size_t(d * (kDistances + 1) + k + 1)] = (sum += r);
            }
        }
    };
    // Change of the squared error when the pair (o, -o) joins at the current n: each offset adds
    // 1/n to the residuals below its count, the nearer one's range twice.
    const auto gain = [&](size_t o) {
        double delta = 0.0;
        for (int d = 0; d < kDirections; ++d) {
            const int a = below[o * kDirections + size_t(d)], b = below[opposite[o] * kDirections + size_t(d)];
            const int lo = std::min(a, b), hi = std::max(a, b);
            const double* pre = &prefix[size_t(d * (kDistances + 1))];
            delta += 2.0 / n * (pre[hi] + pre[lo]) + (hi + 3.0 * lo) / (n * n);
        }
        return delta;
    };
    const auto bestCandidate = [&]() {
        size_t best = candidates.size();
        double bestDelta = 0.0;
        for (size_t c = 0; c < candidates.size(); ++c) {
            if (taken[candidates[c]]) continue;
            const double delta = gain(candidates[c]);
            if (best == candidates.size() || delta < bestDelta) {
                best = c;
                bestDelta = delta;
            }
        }
        return std::pair{best, bestDelta};
    };
    const auto take = [&](size_t o, bool on) {
        taken[o] = on;
        add(o, on ? 1 : -1);
        add(opposite[o], on ? 1 : -1);
    };
    const size_t size = faces.size() + 2 * std::min(pairs, candidates.size());
    for (size_t step = 0; step < pairs && step < candidates.size(); ++step) {
        setSize(faces.size() + 2 * (picked.size() + 1));
        const size_t best = bestCandidate().first;
        picked.push_back(candidates[best]);
        take(candidates[best], true);
    }
    setSize(size);
    for (bool improved = true; improved;) {
        improved = false;
        for (size_t& p : picked) {
            const double before = error;
            take(p, false);
            setSize(size); // n stays, the residuals lose p
            const auto [best, delta] = bestCandidate();
            if (best < candidates.size() && error + delta < before - 1e-12 && candidates[best] != p) {
                p = candidates[best];
                improved = true;
            }
            take(p, true);
            setSize(size);
        }
    }
    std::vector<size_t> chosen = faces;
    for (const size_t p : picked) {
        chosen.push_back(p);
        chosen.push_back(opposite[p]);
    }
    return chosen;
}

/// Q of an absent neighbour leaf: no classes.
const std::array<int64_t, kLeafVoxels> kEmptyLeaf{};

/// The class-id bytes of a packed ClassDistribution.
constexpr uint64_t kClassBytes = 0x00FF00FF00FF00FFull;

/// exp(-x) for x >= 0 from a table (step 1/128, 0 beyond 16): the kernels are evaluated for every
/// neighbour, and std::exp was half of the update's time.
class NegExpTable {
public:
    static constexpr int kPerUnit = 128, kSize = 16 * kPerUnit;
    NegExpTable()
    {
        for (int i = 0; i < kSize; ++i) mValues[i] = std::exp(-(i + 0.5f) / kPerUnit);
    }
    float operator()(float x) const { return x < 16.0f ? mValues[static_cast<int>(x * kPerUnit)] : 0.0f; }

private:
    std::array<float, kSize> mValues;
};
const NegExpTable negExp;

/// exp(x) for x <= 0, an energy relative to the best: the best itself (x = 0, usually one of the
/// few terms) costs no call, and std::exp(0) is 1 exactly, so the result is the same.
inline float expRelative(float x) { return x == 0.0f ? 1.0f : std::exp(x); }

/// What the weight cache reads of one neighbouring leaf.
struct NeighbourLeaf {
    const LeafMask* band = nullptr; ///< null: no band leaf there
    const openvdb::Vec3f* color = nullptr;
    const openvdb::Vec3f* normal = nullptr;
};

/// lambda_ij in 8 bits: 0 = no band neighbour, else 1 + round(254 lambda / lambda_max).
inline uint8_t encodeEdge(float lambda, float lambdaMax)
{
    const float unit = lambdaMax > 0.0f ? std::min(lambda / lambdaMax, 1.0f) : 0.0f;
    return static_cast<uint8_t>(1 + static_cast<int>(unit * 254.0f + 0.5f));
}

struct Candidate {
    float first;    ///< energy: message - unary cost (then its exp relative to the best)
    uint8_t second; ///< class id
};

/// Per-thread scratch: a dense accumulator over class ids and the list of ids it touched.
struct Scratch {
    std::array<int32_t, kNumClassIds> message{}; ///< sum of (encoded lambda - 1) * quanta
    std::array<bool, kNumClassIds> isTouched{};
    std::array<uint8_t, kNumClassIds> touched{};
    std::array<UnaryCosts, kLeafVoxels> unary{};
    std::array<Candidate, kNumClassIds> energy;
    std::vector<uint64_t> neighbourQ; ///< the voxel's band neighbours' packed Q, in stencil order
    std::vector<int32_t> neighbourLambda; ///< their encoded lambda - 1
    std::vector<int64_t> paddedQ; ///< see fillPaddedQ
};

/// Copies the Q of a leaf and of its neighbours up to @a pad voxels away into a dense block of
/// side 8 + 2 pad, x-major like a leaf, so that every stencil offset is one fixed index step.
/// @a leaves: the neighbour leaves' Q by table index (absent: an empty leaf), as the steps keep them.
/// Pad > 0 is the padding known at compile time (every row is then three fixed-size copies: a
/// memmove call per short copy took a third of the time); 0 reads it from @a pad.
template<int Pad>
void fillPaddedQ(const int64_t* const* leaves, const int64_t* const* next, int reachLeaves, int pad, int64_t* padded)
{
    if constexpr (Pad > 0) pad = Pad;
    const int width = 2 * reachLeaves + 1;
    const auto leafOf = [](int v) { return (v >= 0 ? v : v - (kLeafDim - 1)) / kLeafDim; };
    for (int x = -pad; x < kLeafDim + pad; ++x)
        for (int y = -pad; y < kLeafDim + pad; ++y) {
            const int lx = leafOf(x), ly = leafOf(y), row = leafOffset(x - lx * kLeafDim, y - ly * kLeafDim, 0);
            const int64_t* const* column = leaves + ((lx + reachLeaves) * width + ly + reachLeaves) * width + reachLeaves;
            std::memcpy(padded + pad, column[0] + row, kLeafDim * sizeof(int64_t));
            if (next) { // the same row of the next leaf's block: its first read otherwise waits on memory
                const int64_t* const* ahead = next + (column - leaves);
                __builtin_prefetch(ahead[-1] + row + kLeafDim - 1);
                __builtin_prefetch(ahead[0] + row);
                __builtin_prefetch(ahead[0] + row + kLeafDim - 1);
                __builtin_prefetch(ahead[1] + row);
            }
            if constexpr (Pad > 0) {
                static_assert(Pad <= kLeafDim);
                std::memcpy(padded, column[-1] + row + kLeafDim - Pad, Pad * sizeof(int64_t));
                std::memcpy(padded + Pad + kLeafDim, column[1] + row, Pad * sizeof(int64_t));
            } else {
                for (int i = 0; i < pad; ++i) {
                    const int below = i - pad, above = kLeafDim + i;
                    padded[i] = column[leafOf(below)][row + below - leafOf(below) * kLeafDim];
                    padded[pad + kLeafDim + i] = column[leafOf(above)][row + above - leafOf(above) * kLeafDim];
                }
            }
            padded += kLeafDim + 2 * pad;
        }
}

using PaddedQFill = void (*)(const int64_t* const*, const int64_t* const*, int, int, int64_t*);
PaddedQFill paddedQFill(int pad)
{
    constexpr std::array<PaddedQFill, kLeafDim + 1> fixed{fillPaddedQ<0>, fillPaddedQ<1>, fillPaddedQ<2>, fillPaddedQ<3>, fillPaddedQ<4>,
                                                          fillPaddedQ<5>, fillPaddedQ<6>, fillPaddedQ<7>, fillPaddedQ<8>};
    return pad <= kLeafDim ? fixed[size_t(pad)] : fillPaddedQ<0>;
}

/// One voxel's stencil: its neighbours' Q and their encoded lambda_ij.
struct VoxelStencil {
    const int64_t* q;       ///< the voxel's Q in the padded block (fillPaddedQ)
    const int32_t* offsets; ///< per stencil offset: its index step in the padded block
    const uint8_t* edges;   ///< per stencil offset: encoded lambda_ij, 0 = no band neighbour
    int size;
};

/// The pairwise messages of one voxel: scratch.message[id] = sum over its band neighbours j of
/// (encoded lambda_ij - 1) * quanta_j(id), for every class id other than background listed by a
/// band neighbour; those ids are appended to scratch.touched (and flagged in isTouched) in the
/// order they are first met. Returns the number of band neighbours. Integer sums: the two
/// kernels below give the same messages, hence the same Q.
using MessageKernel = int (*)(const VoxelStencil&, Scratch&, int& touchedCount);

/// Portable kernel. Gathers the band neighbours first, compacted without branches (whether an
/// offset has one is as good as random: a branch on it mispredicts half the time; absent leaves
/// read an empty one), so the loads overlap; then accumulates runs of equal neighbours at once:
/// in a settled region neighbours often hold the same Q.
int messagesPortable(const VoxelStencil& v, Scratch& scratch, int& touchedCount)
{
    uint64_t* const nq = scratch.neighbourQ.data();
    int32_t* const nl = scratch.neighbourLambda.data();
    int inBand = 0;
    for (int o = 0; o < v.size; ++o) {
        nq[inBand] = static_cast<uint64_t>(v.q[v.offsets[o]]);
        nl[inBand] = v.edges[o] - 1;
        inBand += v.edges[o] != 0;
    }
    const auto accumulate = [&](uint64_t bits, int32_t lambda) {
        // Empty or background-only neighbours carry no pairwise support.
        if ((bits & kClassBytes) == 0) return;
        for (int slot = 0; slot < ClassDistribution::kSlots; ++slot, bits >>= 16) {
            const int32_t quanta = static_cast<int32_t>((bits >> 8) & 0xFF);
            if (!quanta) break;
            const uint8_t id = static_cast<uint8_t>(bits);
            if (id == 0) continue; // background gives no pairwise support (see header)
            if (!scratch.isTouched[id]) {
                scratch.isTouched[id] = true;
                scratch.touched[touchedCount++] = id;
            }
            scratch.message[id] += lambda * quanta;
        }
    };
    uint64_t run = 0;
    int32_t runLambda = 0;
    for (int o = 0; o < inBand; ++o) {
        if (nq[o] == run) {
            runLambda += nl[o];
            continue;
        }
        accumulate(run, runLambda);
        run = nq[o];
        runLambda = nl[o];
    }
    accumulate(run, runLambda);
    return inBand;
}

#if defined(__GNUC__) && defined(__x86_64__)
#define VDBPAINT_AVX512_MESSAGES 1
#define VDBPAINT_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,bmi")))
/// AVX-512 kernel for stencils of @a Groups groups of 8 offsets, a Q slot (class id, quanta) per
/// 16-bit lane. The neighbours' Q is loaded (8 scalar loads into a vector: a vpgatherdq was no
/// faster on AMD Zen 5), each lane's class id, quanta and lambda kept (in registers: the group
/// count is fixed); then one pass per class present: the lanes holding that class are summed
/// with a multiply-add and retired, until no lane is left. A neighbourhood holds few classes, so
/// this does a few vector passes where the portable loop branches per neighbour and slot.
template<int Groups>
VDBPAINT_AVX512 int messagesAvx512(const VoxelStencil& v, Scratch& scratch, int& touchedCount)
{
    alignas(64) uint16_t ids[32 * Groups];
    __m512i idLanes[Groups], quantaLanes[Groups], lambdaLanes[Groups];
    uint32_t remaining[Groups];
    const __m512i idBits = _mm512_set1_epi16(0x00FF), quantaBits = _mm512_set1_epi16(static_cast<int16_t>(0xFF00));
    int inBand = 0;
#pragma GCC unroll 16
    for (int g = 0; g < Groups; ++g) {
        const int left = v.size - 8 * g;
        const __mmask8 lanes = left >= 8 ? __mmask8(0xFF) : __mmask8((1u << left) - 1);
        const int32_t* o = v.offsets + 8 * g;
        const __m512i q = _mm512_set_epi64(v.q[o[7]], v.q[o[6]], v.q[o[5]], v.q[o[4]], v.q[o[3]], v.q[o[2]], v.q[o[1]], v.q[o[0]]);
        // Each offset's code in the 4 lanes of its Q; lambda = code - 1 where there is a band neighbour.
        const __m512i code = _mm512_maskz_cvtepu8_epi64(lanes, _mm_maskz_loadu_epi8(lanes, v.edges + 8 * g));
        const __m512i codeLanes = _mm512_shufflehi_epi16(_mm512_shufflelo_epi16(code, 0), 0);
        const __mmask32 band = _mm512_test_epi16_mask(codeLanes, codeLanes);
        inBand += __builtin_popcount(band) / ClassDistribution::kSlots;
        lambdaLanes[g] = _mm512_maskz_sub_epi16(band, codeLanes, _mm512_set1_epi16(1));
        idLanes[g] = _mm512_and_si512(q, idBits);
        _mm512_store_si512(ids + 32 * g, idLanes[g]);
        quantaLanes[g] = _mm512_srli_epi16(q, 8);
        // Slots that count: a band neighbour's, listed (quanta > 0), not background (see header).
        remaining[g] = _mm512_mask_test_epi16_mask(_mm512_mask_test_epi16_mask(band, q, idBits), q, quantaBits);
    }
    for (int first = 0;;) {
        while (first < Groups && remaining[first] == 0) ++first;
        if (first == Groups) break;
        const uint16_t id = ids[32 * first + __builtin_ctz(remaining[first])];
        const __m512i idWanted = _mm512_set1_epi16(static_cast<int16_t>(id));
        __m512i sum = _mm512_setzero_si512();
#pragma GCC unroll 16
        for (int g = 0; g < Groups; ++g) { // the groups before first hold no lane left: no match
            const __mmask32 match = _mm512_mask_cmpeq_epi16_mask(remaining[g], idLanes[g], idWanted);
            remaining[g] &= ~match;
            sum = _mm512_add_epi32(sum, _mm512_madd_epi16(_mm512_maskz_mov_epi16(match, quantaLanes[g]), lambdaLanes[g]));
        }
        // Horizontal sum (GCC 12's _mm512_reduce_add_epi32 warns of an uninitialised temporary).
        const __m256i half = _mm256_add_epi32(_mm512_maskz_extracti64x4_epi64(0xFF, sum, 0), _mm512_maskz_extracti64x4_epi64(0xFF, sum, 1));
        __m128i quarter = _mm_add_epi32(_mm256_castsi256_si128(half), _mm256_extracti128_si256(half, 1));
        quarter = _mm_add_epi32(quarter, _mm_shuffle_epi32(quarter, 0x4E));
        quarter = _mm_add_epi32(quarter, _mm_shuffle_epi32(quarter, 0xB1));
        scratch.message[id] = _mm_cvtsi128_si32(quarter);
        scratch.isTouched[id] = true;
        scratch.touched[touchedCount++] = static_cast<uint8_t>(id);
    }
    return inBand;
}

template<size_t... G>
constexpr std::array<MessageKernel, sizeof...(G)> avx512Kernels(std::index_sequence<G...>)
{
    return {messagesAvx512<int(G) + 1>...};
}
#endif

/// The AVX-512 kernel where the CPU has it, @a vectorised asks for it and the stencil has at most
/// 128 offsets (the reference's at 3 voxels' radius: 122), else the portable one.
MessageKernel messageKernel(bool vectorised, size_t stencilSize)
{
#ifdef VDBPAINT_AVX512_MESSAGES
    static const bool hasAvx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                                  __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("bmi");
    constexpr auto kernels = avx512Kernels(std::make_index_sequence<16>());
    const size_t groups = (stencilSize + 7) / 8;
    if (vectorised && hasAvx512 && groups >= 1 && groups <= kernels.size()) return kernels[groups - 1];
#else
    (void)vectorised;
    (void)stencilSize;
#endif
    return messagesPortable;
}

} // namespace internal

MeanFieldSolver::MeanFieldSolver(Scene& scene, const MeanFieldParams& params) : mScene(scene), mParams(params)
{
    const double voxel = scene.voxelSize();
    if (!(params.radius >= voxel)) throw InputError(fmt::format("mean-field radius {} m is below the voxel size {} m", params.radius, voxel));
    if (!(params.sigmaP > 0 && params.sigmaA > 0 && params.sigmaN > 0)) throw InputError("mean-field kernel widths must be positive");
    if (!(params.thetaP >= 0 && params.thetaA >= 0 && params.thetaN >= 0 && params.thetaBackground >= 0))
        throw InputError("mean-field weights must be >= 0");
    if (params.fastStencilSize < 6) throw InputError("fast stencil size must be >= 6");

    const int reach = static_cast<int>(std::floor(params.radius / voxel));
    for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
            for (int k = -reach; k <= reach; ++k) {
                const double d2 = double(i * i + j * j + k * k) * voxel * voxel;
                if ((i | j | k) == 0 || d2 > params.radius * params.radius) continue;
                mStencil.push_back({i, j, k, static_cast<float>(std::exp(-d2 / (2 * params.sigmaP * params.sigmaP)))});
            }
    if (params.method == MeanFieldMethod::Fast && mStencil.size() > size_t(params.fastStencilSize)) {
        // Symmetric (o and -o): a one-sided sample would let labels spread faster one way, and
        // move the boundaries where two classes compete.
        std::vector<std::array<int, 3>> ball;
        for (const Offset& o : mStencil) ball.push_back({o.dx, o.dy, o.dz});
        std::vector<Offset> sample;
        for (const size_t i : internal::isotropicSample(ball, reach, (size_t(params.fastStencilSize) - 6) / 2)) sample.push_back(mStencil[i]);
        mStencil = sample;
    }
    if (mStencil.empty()) throw InputError("mean-field radius gives an empty neighbourhood");
    // In memory order of the neighbours (x-major leaf offsets): the messages are integer sums, so
    // the order changes nothing but the cache behaviour.
    std::sort(mStencil.begin(), mStencil.end(),
              [](const Offset& a, const Offset& b) { return std::tie(a.dx, a.dy, a.dz) < std::tie(b.dx, b.dy, b.dz); });
    mReachLeaves = (reach + internal::kLeafDim - 1) / internal::kLeafDim;
    for (const Offset& o : mStencil) mPadding = std::max({mPadding, std::abs(o.dx), std::abs(o.dy), std::abs(o.dz)});
    const int side = internal::kLeafDim + 2 * mPadding;
    for (const Offset& o : mStencil) mPaddedOffsets.push_back((o.dx * side + o.dy) * side + o.dz);
    // Whole groups of 8: the vector kernel's last group reads the voxel itself there (lambda 0).
    mPaddedOffsets.resize((mPaddedOffsets.size() + 7) / 8 * 8, 0);
    const int width = 2 * mReachLeaves + 1;
    for (int n = 0; n < internal::kLeafVoxels; ++n)
        for (const Offset& o : mStencil) {
            const int nx = (n >> 6) + o.dx, ny = ((n >> 3) & 7) + o.dy, nz = (n & 7) + o.dz;
            const int table = (((nx >> 3) + mReachLeaves) * width + (ny >> 3) + mReachLeaves) * width + (nz >> 3) + mReachLeaves;
            mHops.push_back(uint32_t(table) << 16 | uint32_t(internal::leafOffset(nx & 7, ny & 7, nz & 7)));
        }
    mLambdaMax = static_cast<float>(params.thetaP + params.thetaA + params.thetaN);
    refresh();
}

template<typename Visit>
void MeanFieldSolver::forEachNeighbourLeaf(size_t leaf, Visit&& visit) const
{
    const size_t cells = neighbourCells();
    const int32_t* neighbours = mNeighbourLeaves.data() + leaf * cells;
    for (size_t t = 0; t < cells; ++t) {
        if (neighbours[t] < 0) continue;
        const BandLeaf& b = mLeaves[neighbours[t]];
        if (b.color && b.normal) visit(static_cast<int>(t), b);
    }
}

void MeanFieldSolver::buildEdges()
{
    using namespace internal;
    const float kA = static_cast<float>(1.0 / (2 * mParams.sigmaA * mParams.sigmaA));
    const float kN = static_cast<float>(1.0 / (2 * mParams.sigmaN * mParams.sigmaN));
    const float thetaP = static_cast<float>(mParams.thetaP), thetaA = static_cast<float>(mParams.thetaA),
                thetaN = static_cast<float>(mParams.thetaN);
    const size_t stencil = mStencil.size();
    const int width = 2 * mReachLeaves + 1;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mLeaves.size()), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<NeighbourLeaf> table(size_t(width) * width * width);
        for (size_t i = range.begin(); i < range.end(); ++i) {
            BandLeaf& leaf = mLeaves[i];
            const LeafMask& band = leaf.q->getValueMask();
            leaf.bandCount = static_cast<int>(band.countOn());
            leaf.edges.clear();
            if (!leaf.color || !leaf.normal) continue;
            std::fill(table.begin(), table.end(), NeighbourLeaf{});
            forEachNeighbourLeaf(i, [&](int t, const BandLeaf& b) {
                table[t] = {&b.q->getValueMask(), b.color->buffer().data(), b.normal->buffer().data()};
            });
            leaf.edges.assign(size_t(leaf.bandCount) * stencil, 0);
            uint8_t* edge = leaf.edges.data();
            for (auto it = band.beginOn(); it; ++it, edge += stencil) {
                const int n = static_cast<int>(it.pos());
                const openvdb::Vec3f ci = leaf.color->getValue(n), ni = leaf.normal->getValue(n);
                const uint32_t* hop = &mHops[size_t(n) * stencil];
                for (size_t o = 0; o < stencil; ++o) {
                    const NeighbourLeaf& nb = table[hop[o] >> 16];
                    const int m = static_cast<int>(hop[o] & 0xFFFF);
                    if (!nb.band || !nb.band->isOn(m)) continue;
                    const float lambda = thetaP * mStencil[o].positionKernel + thetaA * negExp(kA * (ci - nb.color[m]).lengthSqr()) +
                                         thetaN * negExp(kN * (ni - nb.normal[m]).lengthSqr());
                    edge[o] = encodeEdge(lambda, mLambdaMax);
                }
            }
        }
    });
}

MeanFieldSolver::~MeanFieldSolver() = default;

void MeanFieldSolver::refresh()
{
    Scene& scene = mScene;
    const float trunc = static_cast<float>(scene.truncation());
    if (!scene.labelQ) {
        scene.labelQ = openvdb::Int64Grid::create(0);
        scene.labelQ->setName("label_q");
        scene.labelQ->setTransform(scene.transform());
    }
    openvdb::Int64Tree& qTree = scene.labelQ->tree();

    // Band masks of the sdf leaves, in parallel.
    openvdb::tree::LeafManager<const openvdb::FloatTree> sdfLeaves(scene.sdf->tree());
    std::vector<LeafMask> bandMasks(sdfLeaves.leafCount());
    sdfLeaves.foreach([&](const FloatLeaf& leaf, size_t i) {
        LeafMask m;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (std::abs(*it) < trunc) m.setOn(it.pos());
        bandMasks[i] = m;
    });
    // Topology of Q follows the band: new voxels start empty (their first step sets them from the
    // unary), voxels that left the band are switched off.
    // Boxes, not leaf pointers: pruneInactive below deletes leaves that emptied.
    std::vector<openvdb::CoordBBox> changed;
    for (auto it = qTree.beginLeaf(); it; ++it)
        if (!scene.sdf->tree().probeConstLeaf(it->origin())) {
            it->setValuesOff();
            changed.push_back(it->getNodeBoundingBox());
        }
    for (size_t i = 0; i < sdfLeaves.leafCount(); ++i) {
        if (bandMasks[i].isOff() && !qTree.probeConstLeaf(sdfLeaves.leaf(i).origin())) continue;
        QLeaf* q = qTree.touchLeaf(sdfLeaves.leaf(i).origin());
        if (q->getValueMask() == bandMasks[i]) continue;
        const LeafMask leaving = q->getValueMask() & !bandMasks[i], entering = bandMasks[i] & !q->getValueMask();
        for (auto off = leaving.beginOn(); off; ++off) q->setValueOff(off.pos(), 0);
        for (auto on = entering.beginOn(); on; ++on) q->setValueOn(on.pos(), 0);
        changed.push_back(q->getNodeBoundingBox());
    }
    openvdb::tools::pruneInactive(qTree);

    // Normals from the sdf gradient (OpenVDB's leaf-parallel operator), unit length.
    mNormals = openvdb::tools::gradient(*scene.sdf);
    openvdb::tree::LeafManager<openvdb::Vec3fTree> normalLeaves(mNormals->tree());
    normalLeaves.foreach([](Vec3Leaf& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            openvdb::Vec3f n = *it;
            const float len = n.length();
            it.setValue(len > 1e-12f ? n / len : openvdb::Vec3f(0.0f));
        }
    });

    // Leaf table; leaves whose band changed, and their neighbours, must be recomputed.
    std::unordered_map<openvdb::Coord, int32_t> oldIndex;
    oldIndex.swap(mLeafIndex);
    std::vector<BandLeaf> old;
    old.swap(mLeaves);
    for (auto it = qTree.beginLeaf(); it; ++it) {
        BandLeaf leaf;
        leaf.q = &*it;
        leaf.color = scene.color->tree().probeConstLeaf(it->origin());
        leaf.normal = mNormals->tree().probeConstLeaf(it->origin());
        if (auto o = oldIndex.find(it->origin()); o != oldIndex.end()) {
            leaf.pending = old[o->second].pending;
            leaf.dirty = old[o->second].dirty;
        }
        mLeafIndex.emplace(it->origin(), static_cast<int32_t>(mLeaves.size()));
        mLeaves.push_back(leaf);
    }
    // The (2 reach + 1)^3 leaf positions around each leaf, looked up once: steps visit them for
    // every leaf they update.
    const int width = 2 * mReachLeaves + 1, cells = static_cast<int>(neighbourCells());
    mNeighbourLeaves.assign(mLeaves.size() * size_t(cells), -1);
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        const openvdb::Coord origin = mLeaves[i].q->origin();
        for (int t = 0; t < cells; ++t) {
            const openvdb::Coord o = origin + openvdb::Coord((t / (width * width) - mReachLeaves) * internal::kLeafDim,
                                                             ((t / width) % width - mReachLeaves) * internal::kLeafDim,
                                                             (t % width - mReachLeaves) * internal::kLeafDim);
            if (auto it = mLeafIndex.find(o); it != mLeafIndex.end()) mNeighbourLeaves[i * size_t(cells) + size_t(t)] = it->second;
        }
    });
    // And their Q buffers as a step reads them (an empty leaf where there is no band leaf with
    // colours and normals): a step then reads one contiguous table per leaf.
    mNeighbourQ.assign(mLeaves.size() * size_t(cells), internal::kEmptyLeaf.data());
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        forEachNeighbourLeaf(i, [&](int t, const BandLeaf& b) { mNeighbourQ[i * size_t(cells) + size_t(t)] = b.q->buffer().data(); });
    });
    buildEdges();
    for (const openvdb::CoordBBox& box : changed) markDirty(box);
}

void MeanFieldSolver::addUnarySource(std::shared_ptr<const UnarySource> source)
{
    mSources.push_back(std::move(source));
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

void MeanFieldSolver::replaceUnarySource(const UnarySource* previous, std::shared_ptr<const UnarySource> source)
{
    const auto it = std::find_if(mSources.begin(), mSources.end(), [&](const auto& s) { return s.get() == previous; });
    if (previous && it != mSources.end()) *it = std::move(source);
    else mSources.push_back(std::move(source));
    for (BandLeaf& leaf : mLeaves) leaf.pending = leaf.dirty = true;
}

void MeanFieldSolver::markDirty(const openvdb::CoordBBox& box)
{
    if (box.empty()) return;
    const int reach = mReachLeaves * internal::kLeafDim;
    const openvdb::Coord lo = (box.min() - openvdb::Coord(reach)) & ~(internal::kLeafDim - 1);
    const openvdb::Coord hi = box.max() + openvdb::Coord(reach);
    for (int x = lo.x(); x <= hi.x(); x += internal::kLeafDim)
        for (int y = lo.y(); y <= hi.y(); y += internal::kLeafDim)
            for (int z = lo.z(); z <= hi.z(); z += internal::kLeafDim)
                if (auto it = mLeafIndex.find(openvdb::Coord(x, y, z)); it != mLeafIndex.end())
                    mLeaves[it->second].pending = mLeaves[it->second].dirty = true;
}

void MeanFieldSolver::forgetClasses(const std::vector<int>& classes)
{
    if (classes.empty()) return;
    std::array<bool, internal::kNumClassIds> forget{};
    for (int c : classes)
        if (c >= 0 && c < internal::kNumClassIds) forget[c] = true;
    tbb::parallel_for(size_t(0), mLeaves.size(), [&](size_t i) {
        BandLeaf& leaf = mLeaves[i];
        int64_t* q = leaf.q->buffer().data();
        bool changed = false;
        for (auto it = leaf.q->getValueMask().beginOn(); it; ++it) {
            const int top = ClassDistribution::unpack(q[it.pos()]).top();
            if (top >= 0 && forget[top]) {
                q[it.pos()] = 0;
                changed = true;
            }
        }
        if (changed) leaf.pending = leaf.dirty = true;
    });
    // Neighbours of forgotten voxels must be recomputed as well.
    for (size_t i = 0; i < mLeaves.size(); ++i)
        if (mLeaves[i].dirty) markDirty(mLeaves[i].q->getNodeBoundingBox());
}

bool MeanFieldSolver::vectorisedMessages() const
{
    return internal::messageKernel(mParams.vectorised, mStencil.size()) != internal::messagesPortable;
}

size_t MeanFieldSolver::bandVoxelCount() const { return mScene.labelQ->activeVoxelCount(); }

double MeanFieldSolver::edgeBytesPerVoxel() const { return static_cast<double>(mStencil.size()); }

double MeanFieldSolver::qBytesPerVoxel() const
{
    const double n = static_cast<double>(std::max<openvdb::Index64>(1, mScene.labelQ->activeVoxelCount()));
    return static_cast<double>(mScene.labelQ->memUsage()) / n;
}

MeanFieldStepStats MeanFieldSolver::step() { return run(nullptr); }
MeanFieldStepStats MeanFieldSolver::step(const openvdb::CoordBBox& region) { return run(&region); }

MeanFieldStepStats MeanFieldSolver::run(const openvdb::CoordBBox* region)
{
    using namespace internal;
    MeanFieldStepStats stats;
    std::vector<int32_t> scheduled;
    for (size_t i = 0; i < mLeaves.size(); ++i) {
        if (!mLeaves[i].pending) continue;
        if (region && !region->hasOverlap(mLeaves[i].q->getNodeBoundingBox())) continue;
        scheduled.push_back(static_cast<int32_t>(i));
    }
    stats.leavesVisited = scheduled.size();
    if (scheduled.empty()) return stats;

    const size_t stencil = mStencil.size();
    const float messageUnit = mLambdaMax / (254.0f * 255.0f); // encoded lambda x quanta -> lambda x probability
    const float thetaBg = static_cast<float>(mParams.thetaBackground);
    UnaryCosts background;
    background.count = 1;
    background.otherCost = thetaBg;
    const int numClasses = static_cast<int>(mScene.classes.size());
    const int quantumConfident = static_cast<int>(std::ceil(mParams.confidence * 255.0));
    const openvdb::Int32Tree* userTree = mScene.userLabel ? &mScene.userLabel->tree() : nullptr;
    const MessageKernel messages = messageKernel(mParams.vectorised, stencil);
    const PaddedQFill fillPadded = paddedQFill(mPadding);
    const int side = kLeafDim + 2 * mPadding;
    const auto paddedIndex = [&](int n) { return (((n >> 6) + mPadding) * side + ((n >> 3) & 7) + mPadding) * side + (n & 7) + mPadding; };

    std::vector<uint8_t> leafChanged(scheduled.size(), 0);
    std::vector<size_t> leafUpdated(scheduled.size(), 0), leafLabelChanges(scheduled.size(), 0);
    std::vector<int> leafMaxChange(scheduled.size(), 0);
    tbb::enumerable_thread_specific<Scratch> scratchPool;

    // Gauss-Seidel by blocks of leaves: the scheduled leaves are grouped into blocks of
    // blockLeaves^3 leaves, and each block is swept by one task, leaf after leaf and voxel after
    // voxel, in place (alternately forwards and backwards). Blocks whose coordinates agree modulo 2
    // are at least blockLeaves >= reach leaves apart and cannot see each other, so the 8 block
    // colours run one after another, each colour's blocks in parallel: no races, the same result
    // for any thread count. Labels travel across a whole block per sweep (a Jacobi iteration moved
    // them one voxel), and a block's neighbourhood stays in cache while it is swept.
    const int blockLeaves = std::max(4, mReachLeaves);
    const auto floorDiv = [](int v, int d) { return v >= 0 ? v / d : -((-v + d - 1) / d); };
    std::vector<std::pair<openvdb::Coord, size_t>> keyed; // (block, index in scheduled)
    keyed.reserve(scheduled.size());
    for (size_t s = 0; s < scheduled.size(); ++s) {
        const openvdb::Coord o = mLeaves[scheduled[s]].q->origin();
        keyed.emplace_back(openvdb::Coord(floorDiv(o.x() >> 3, blockLeaves), floorDiv(o.y() >> 3, blockLeaves), floorDiv(o.z() >> 3, blockLeaves)), s);
    }
    const auto colourOf = [](const openvdb::Coord& b) { return (b.x() & 1) << 2 | (b.y() & 1) << 1 | (b.z() & 1); };
    std::sort(keyed.begin(), keyed.end(), [&](const auto& a, const auto& b) {
        const int ca = colourOf(a.first), cb = colourOf(b.first);
        if (ca != cb) return ca < cb;
        return a.first != b.first ? a.first < b.first : a.second < b.second;
    });
    std::array<std::vector<std::pair<size_t, size_t>>, 8> blocks; // per colour: [begin, end) into keyed
    for (size_t i = 0; i < keyed.size();) {
        size_t j = i + 1;
        while (j < keyed.size() && keyed[j].first == keyed[i].first) ++j;
        blocks[colourOf(keyed[i].first)].emplace_back(i, j);
        i = j;
    }
    const bool backwards = (mSweeps++ & 1) != 0;
    const auto updateBlock = [&](size_t begin, size_t end) {
        Scratch& scratch = scratchPool.local();
        scratch.neighbourQ.resize(stencil);
        scratch.neighbourLambda.resize(stencil);
        scratch.paddedQ.resize(size_t(side) * side * side);
        // The r-th leaf of the block in this step's sweep order, as an index into scheduled.
        const auto sweptAt = [&](size_t r) { return keyed[backwards ? begin + end - 1 - r : r].second; };
        for (size_t r = begin; r < end; ++r) {
            const size_t s = sweptAt(r);
            const BandLeaf& leaf = mLeaves[scheduled[s]];
            const openvdb::Coord origin = leaf.q->origin();
            const int32_t next = r + 1 < end ? scheduled[sweptAt(r + 1)] : -1;
            fillPadded(mNeighbourQ.data() + size_t(scheduled[s]) * neighbourCells(),
                       next >= 0 ? mNeighbourQ.data() + size_t(next) * neighbourCells() : nullptr, mReachLeaves, mPadding, scratch.paddedQ.data());
            if (r + 2 < end) __builtin_prefetch(&mLeaves[scheduled[sweptAt(r + 2)]]);
            if (next >= 0 && !mLeaves[next].edges.empty()) __builtin_prefetch(mLeaves[next].edges.data());

            // Unaries: the sources in order where they cover the voxel, eq. (5) elsewhere.
            LeafMask covered;
            for (const auto& source : mSources) source->leafUnaries(origin, scratch.unary.data(), covered);
            const LabelLeaf* user = userTree ? userTree->probeConstLeaf(origin) : nullptr;

            int64_t* const q = leaf.q->buffer().data();
            const LeafMask& band = leaf.q->getValueMask();
            size_t updated = 0, labelChanges = 0;
            int maxChange = 0;
            bool changed = false;
            int rank = backwards ? leaf.bandCount - 1 : 0; // of the voxel among the leaf's band voxels
            // The band voxels in offset order (or its reverse), by the set bits of the mask's words.
            constexpr int kWords = int(LeafMask::WORD_COUNT);
            for (int w = 0; w < kWords; ++w) {
                const int word = backwards ? kWords - 1 - w : w;
                for (uint64_t bits = band.template getWord<uint64_t>(word); bits;) {
                    const int bit = backwards ? 63 - __builtin_clzll(bits) : __builtin_ctzll(bits);
                    bits ^= uint64_t(1) << bit;
                    const int n = word * 64 + bit;
                    const int k = backwards ? rank-- : rank++;
                    const int64_t old = q[n];
                    int64_t result;
                    if (user && user->isValueOn(n) && user->getValue(n) > 0) {
                        result = ClassDistribution::certain(user->getValue(n)); // eq. (6): clamped
                    } else if (!leaf.dirty && ClassDistribution::unpack(old).quanta[0] >= quantumConfident) {
                        continue; // adaptive scheduling: confident voxels are left alone
                    } else if (leaf.edges.empty()) {
                        continue;
                    } else {
                        ++updated;
                        int touchedCount = 0;
                        const int inBand = messages({scratch.paddedQ.data() + paddedIndex(n), mPaddedOffsets.data(),
                                                     leaf.edges.data() + size_t(k) * stencil, static_cast<int>(stencil)},
                                                    scratch, touchedCount);
                        // Candidates: classes with a message, and the classes the unary lists.
                        const UnaryCosts& u = covered.isOn(n) ? scratch.unary[n] : background;
                        for (int c = 0; c < u.count; ++c)
                            if (!scratch.isTouched[u.classes[c]]) {
                                scratch.isTouched[u.classes[c]] = true;
                                scratch.touched[touchedCount++] = u.classes[c];
                            }
                        const float scale = messageUnit / static_cast<float>(std::max(inBand, 1));
                        Candidate* const energy = scratch.energy.data();
                        for (int c = 0; c < touchedCount; ++c) {
                            const uint8_t id = scratch.touched[c];
                            float cost = u.otherCost;
                            for (int k = 0; k < u.count; ++k)
                                if (u.classes[k] == id) cost = u.costs[k];
                            energy[c] = {static_cast<float>(scratch.message[id]) * scale - cost, id};
                            scratch.message[id] = 0;
                            scratch.isTouched[id] = false;
                        }
                        // Z over every class of the table: the unlisted ones sit at -otherCost.
                        const int top = std::min(touchedCount, ClassDistribution::kSlots);
                        const auto better = [](const Candidate& a, const Candidate& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); };
                        if (touchedCount <= 8) { // usually 2-3 candidates: insertion sort beats the heap
                            for (int c = 1; c < touchedCount; ++c)
                                for (int j = c; j > 0 && better(energy[j], energy[j - 1]); --j) std::swap(energy[j], energy[j - 1]);
                        } else { // a full sort: Z below is summed in this order, the same for either kernel
                            std::sort(energy, energy + touchedCount, better);
                        }
                        const float best = touchedCount ? std::max(energy[0].first, -u.otherCost) : -u.otherCost;
                        const float unlisted = expRelative(-u.otherCost - best);
                        float sum = static_cast<float>(std::max(0, numClasses - touchedCount)) * unlisted;
                        for (int c = 0; c < touchedCount; ++c) sum += (energy[c].first = expRelative(energy[c].first - best)); // now e^(E - best)
                        ClassDistribution d;
                        int slots = 0;
                        for (int c = 0; c < top; ++c) {
                            if (!(energy[c].first > unlisted)) break; // no better than an unlisted class
                            const int quanta = static_cast<int>(255.0f * energy[c].first / sum + 0.5f);
                            if (quanta <= 0) break;
                            d.classes[slots] = energy[c].second;
                            d.quanta[slots++] = static_cast<uint8_t>(std::min(quanta, 255));
                        }
                        result = d.pack();
                    }
                    if (result != old) {
                        changed = true;
                        q[n] = scratch.paddedQ[paddedIndex(n)] = result; // the voxels after it see it (Gauss-Seidel)
                        const ClassDistribution before = ClassDistribution::unpack(old), after = ClassDistribution::unpack(result);
                        if (after.top() != before.top()) ++labelChanges;
                        maxChange = std::max(maxChange, largestChange(before, after));
                    }
                }
            }
            leafChanged[s] = changed;
            leafUpdated[s] = updated;
            leafLabelChanges[s] = labelChanges;
            leafMaxChange[s] = maxChange;
        }
    };
    for (const auto& colour : blocks)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, colour.size()), [&](const tbb::blocked_range<size_t>& range) {
            for (size_t b = range.begin(); b < range.end(); ++b) updateBlock(colour[b].first, colour[b].second);
        });

    // A leaf that changed makes its neighbourhood pending.
    for (size_t s = 0; s < scheduled.size(); ++s) {
        BandLeaf& leaf = mLeaves[scheduled[s]];
        leaf.pending = leaf.dirty = false;
        stats.voxelsUpdated += leafUpdated[s];
        stats.changedLabels += leafLabelChanges[s];
        stats.largestChange = std::max(stats.largestChange, leafMaxChange[s] / 255.0f);
    }
    for (size_t s = 0; s < scheduled.size(); ++s) {
        if (!leafChanged[s]) continue;
        const size_t cells = neighbourCells();
        for (size_t t = 0; t < cells; ++t)
            if (const int32_t n = mNeighbourLeaves[size_t(scheduled[s]) * cells + t]; n >= 0) mLeaves[n].pending = true;
    }
    return stats;
}

void MeanFieldSolver::writeLabels()
{
    openvdb::Int32Grid::Ptr labels = mScene.createLabelGrid("label");
    labels->tree().topologyUnion(mScene.labelQ->tree());
    openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(labels->tree());
    const openvdb::Int64Tree& qTree = mScene.labelQ->tree();
    leaves.foreach([&](LabelLeaf& leaf, size_t) {
        const QLeaf* q = qTree.probeConstLeaf(leaf.origin());
        if (!q) return;
        for (auto it = leaf.beginValueOn(); it; ++it)
            it.setValue(std::max(0, ClassDistribution::unpack(q->getValue(it.pos())).top()));
    });
    mScene.label = labels;
}

} // namespace vdbpaint
