#include "vdbpaint/label/internal/MessageKernels.h"

#include "vdbpaint/scene/ClassDistribution.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <cstring>
#include <utility>

namespace vdbpaint::internal {

namespace {

/// The class-id bytes of a packed ClassDistribution.
constexpr uint64_t kClassBytes = 0x00FF00FF00FF00FFull;

/// The generic fill's ends of a row: the @a pad voxels before and after the leaf's, at any pad.
void fillRowEnds(const int64_t* const* column, int x, int y, int pad, int64_t* padded)
{
    for (int i = 0; i < pad; ++i) {
        const int below = i - pad, above = kLeafDim + i;
        padded[i] = column[leafStep(below)][QLeaf::coordToOffset(openvdb::Coord(x, y, below))];
        padded[pad + kLeafDim + i] = column[leafStep(above)][QLeaf::coordToOffset(openvdb::Coord(x, y, above))];
    }
}

/// See PaddedQFill. Pad > 0 is the padding known at compile time (every row is then three
/// fixed-size copies); 0 reads it from @a pad.
template<int Pad>
void fillPaddedQ(const int64_t* const* leaves, const int64_t* const* next, int reachLeaves, int pad, int64_t* padded)
{
    static_assert(Pad <= kLeafDim);
    if constexpr (Pad > 0) pad = Pad;
    for (int x = -pad; x < kLeafDim + pad; ++x)
        for (int y = -pad; y < kLeafDim + pad; ++y) {
            const int row = static_cast<int>(QLeaf::coordToOffset(openvdb::Coord(x, y, 0)));
            const int64_t* const* column = leaves + neighbourCell(openvdb::Coord(leafStep(x), leafStep(y), 0), reachLeaves);
            std::memcpy(padded + pad, column[0] + row, kLeafDim * sizeof(int64_t));
            if (next) { // the same row of the next leaf's block: its first read otherwise waits on memory
                const int64_t* const* ahead = next + (column - leaves);
                __builtin_prefetch(ahead[-1] + row + kLeafDim - 1);
                __builtin_prefetch(ahead[0] + row);
                __builtin_prefetch(ahead[0] + row + kLeafDim - 1);
                __builtin_prefetch(ahead[1] + row);
            }
            if constexpr (Pad > 0) {
                std::memcpy(padded, column[-1] + row + kLeafDim - Pad, Pad * sizeof(int64_t));
                std::memcpy(padded + Pad + kLeafDim, column[1] + row, Pad * sizeof(int64_t));
            } else {
                fillRowEnds(column, x, y, pad, padded);
            }
            padded += kLeafDim + 2 * pad;
        }
}

template<size_t... P>
constexpr std::array<PaddedQFill, sizeof...(P)> paddedQFills(std::index_sequence<P...>)
{
    return {fillPaddedQ<int(P)>...};
}

} // namespace

PaddedQFill paddedQFill(int pad)
{
    constexpr auto fixed = paddedQFills(std::make_index_sequence<kLeafDim + 1>());
    return pad <= kLeafDim ? fixed[size_t(pad)] : fillPaddedQ<0>;
}

/// Gathers the band neighbours first, compacted without branches (whether an offset has one is
/// unpredictable; absent leaves read an empty one), so the loads overlap; then accumulates runs of
/// equal neighbours at once: in a settled region neighbours often hold the same Q.
int messagesPortable(const VoxelStencil& v, MessageScratch& scratch, int& touchedCount)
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
            if (id == 0) continue; // background gives no pairwise support (see MeanFieldSolver.h)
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

namespace {

/// AVX-512 kernel for stencils of @a Groups groups of 8 offsets, a Q slot (class id, quanta) per
/// 16-bit lane. The neighbours' Q is loaded (8 scalar loads into a vector), each lane's class id,
/// quanta and lambda kept (in registers: the group count is fixed); then one pass per class
/// present: the lanes holding that class are summed with a multiply-add and retired, until no
/// lane is left. A neighbourhood holds few classes, so this does a few vector passes where the
/// portable loop branches per neighbour and slot.
template<int Groups>
VDBPAINT_AVX512 int messagesAvx512(const VoxelStencil& v, MessageScratch& scratch, int& touchedCount)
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
        // Slots that count: a band neighbour's, listed (quanta > 0), not background (see MeanFieldSolver.h).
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

} // namespace
#endif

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

} // namespace vdbpaint::internal
