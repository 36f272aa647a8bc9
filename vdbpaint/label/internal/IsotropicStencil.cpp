#include "vdbpaint/label/internal/IsotropicStencil.h"

#include "vdbpaint/core/Error.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

namespace vdbpaint::internal {

namespace {

using Ball = std::vector<std::array<int, 3>>;

constexpr int kDirections = 100, kDistances = 25;

/// below[o * kDirections + d]: how many of the distances t_k = -reach + 2 reach (k + 1/2) / K lie
/// below offset o's projection on direction d (o is beyond t_k for those k).
std::vector<int> distancesBelow(const Ball& ball, int reach)
{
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
    return below;
}

/// The ball's shares: [d * kDistances + k] is the share of its offsets beyond t_k along direction d.
std::vector<double> ballShares(const std::vector<int>& below, size_t ballSize)
{
    std::vector<double> target(kDirections * kDistances, 0.0);
    for (size_t o = 0; o < ballSize; ++o)
        for (int d = 0; d < kDirections; ++d)
            for (int k = 0; k < below[o * kDirections + size_t(d)]; ++k) target[size_t(d * kDistances + k)] += 1.0 / double(ballSize);
    return target;
}

/// Per offset of @a ball, the index of its opposite -o.
std::vector<size_t> opposites(const Ball& ball, int reach)
{
    const int width = 2 * reach + 1;
    const auto cell = [&](int x, int y, int z) { return size_t(((x + reach) * width + y + reach) * width + z + reach); };
    std::vector<size_t> indexOf(size_t(width) * width * width, ball.size());
    for (size_t i = 0; i < ball.size(); ++i) indexOf[cell(ball[i][0], ball[i][1], ball[i][2])] = i;
    std::vector<size_t> opposite(ball.size());
    for (size_t i = 0; i < ball.size(); ++i) opposite[i] = indexOf[cell(-ball[i][0], -ball[i][1], -ball[i][2])];
    return opposite;
}

/// The selection behind isotropicSample: the chosen offsets' counts beyond each distance, and
/// the squared error of their shares against the ball's.
class IsotropicSelection {
public:
    IsotropicSelection(const Ball& ball, int reach);
    std::vector<size_t> select(size_t pairs);

private:
    void add(size_t o, int sign);
    void take(size_t o, bool on);
    void setSize(size_t size);
    double gain(size_t o) const;
    std::pair<size_t, double> bestCandidate() const;
    void pickGreedily(size_t pairs);
    bool improveBySwaps(size_t size);

    std::vector<int> mBelow;
    std::vector<double> mTarget;
    std::vector<size_t> mOpposite;
    std::vector<size_t> mFaces, mCandidates, mPicked; ///< candidates: one offset of each other +-pair
    std::vector<bool> mTaken;
    std::vector<int> mCounts;
    /// [d * (K + 1) + k]: sum over j < k of the residual counts / n - target at direction d.
    std::vector<double> mPrefix;
    double mN = 1.0, mError = 0.0;
};

IsotropicSelection::IsotropicSelection(const Ball& ball, int reach)
    : mBelow(distancesBelow(ball, reach)), mTarget(ballShares(mBelow, ball.size())), mOpposite(opposites(ball, reach)),
      mTaken(ball.size(), false), mCounts(mTarget.size(), 0), mPrefix(kDirections * (kDistances + 1))
{
    for (size_t i = 0; i < ball.size(); ++i) {
        const auto& o = ball[i];
        if (std::abs(o[0]) + std::abs(o[1]) + std::abs(o[2]) == 1) mFaces.push_back(i);
        else if (o > std::array<int, 3>{0, 0, 0}) mCandidates.push_back(i);
    }
    for (const size_t f : mFaces) add(f, 1);
}

void IsotropicSelection::add(size_t o, int sign)
{
    for (int d = 0; d < kDirections; ++d)
        for (int k = 0, end = mBelow[o * kDirections + size_t(d)]; k < end; ++k) mCounts[size_t(d * kDistances + k)] += sign;
}

void IsotropicSelection::take(size_t o, bool on)
{
    mTaken[o] = on;
    add(o, on ? 1 : -1);
    add(mOpposite[o], on ? 1 : -1);
}

/// Recomputes the residuals, their prefix sums and the error for a sample of @a size offsets.
void IsotropicSelection::setSize(size_t size)
{
    mN = double(size);
    mError = 0.0;
    for (int d = 0; d < kDirections; ++d) {
        double sum = 0.0;
        mPrefix[size_t(d * (kDistances + 1))] = 0.0;
        for (int k = 0; k < kDistances; ++k) {
            const double r = mCounts[size_t(d * kDistances + k)] / mN - mTarget[size_t(d * kDistances + k)];
            mError += r * r;
            mPrefix[size_t(d * (kDistances + 1) + k + 1)] = (sum += r);
        }
    }
}

/// Change of the squared error when the pair (o, -o) joins at the current n: each offset adds 1/n
/// to the residuals below its count, the nearer one's range twice.
double IsotropicSelection::gain(size_t o) const
{
    double delta = 0.0;
    for (int d = 0; d < kDirections; ++d) {
        const int a = mBelow[o * kDirections + size_t(d)], b = mBelow[mOpposite[o] * kDirections + size_t(d)];
        const int lo = std::min(a, b), hi = std::max(a, b);
        const double* pre = &mPrefix[size_t(d * (kDistances + 1))];
        delta += 2.0 / mN * (pre[hi] + pre[lo]) + (hi + 3.0 * lo) / (mN * mN);
    }
    return delta;
}

/// The untaken candidate (index into mCandidates, mCandidates.size() if none) lowering the error most, and that change.
std::pair<size_t, double> IsotropicSelection::bestCandidate() const
{
    size_t best = mCandidates.size();
    double bestDelta = 0.0;
    for (size_t c = 0; c < mCandidates.size(); ++c) {
        if (mTaken[mCandidates[c]]) continue;
        const double delta = gain(mCandidates[c]);
        if (best == mCandidates.size() || delta < bestDelta) {
            best = c;
            bestDelta = delta;
        }
    }
    return {best, bestDelta};
}

void IsotropicSelection::pickGreedily(size_t pairs)
{
    for (size_t step = 0; step < pairs && step < mCandidates.size(); ++step) {
        setSize(mFaces.size() + 2 * (mPicked.size() + 1));
        const size_t best = bestCandidate().first;
        mPicked.push_back(mCandidates[best]);
        take(mCandidates[best], true);
    }
}

/// One pass replacing each picked pair by the best candidate where that lowers the error; true if any did.
bool IsotropicSelection::improveBySwaps(size_t size)
{
    bool improved = false;
    for (size_t& p : mPicked) {
        const double before = mError;
        take(p, false);
        setSize(size); // n stays, the residuals lose p
        const auto [best, delta] = bestCandidate();
        if (best < mCandidates.size() && mError + delta < before - 1e-12 && mCandidates[best] != p) {
            p = mCandidates[best];
            improved = true;
        }
        take(p, true);
        setSize(size);
    }
    return improved;
}

std::vector<size_t> IsotropicSelection::select(size_t pairs)
{
    const size_t size = mFaces.size() + 2 * std::min(pairs, mCandidates.size());
    pickGreedily(pairs);
    setSize(size);
    while (improveBySwaps(size)) {}
    std::vector<size_t> chosen = mFaces;
    for (const size_t p : mPicked) {
        chosen.push_back(p);
        chosen.push_back(mOpposite[p]);
    }
    return chosen;
}

} // namespace

std::vector<size_t> isotropicSample(const Ball& ball, int reach, size_t pairs) { return IsotropicSelection(ball, reach).select(pairs); }

int ballReach(const MeanFieldParams& params, double voxel) { return static_cast<int>(std::floor(params.radius / voxel)); }

std::vector<StencilOffset> meanFieldStencil(const MeanFieldParams& params, double voxel)
{
    const int reach = ballReach(params, voxel);
    std::vector<StencilOffset> stencil;
    for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
            for (int k = -reach; k <= reach; ++k) {
                const double d2 = double(i * i + j * j + k * k) * voxel * voxel;
                if ((i | j | k) == 0 || d2 > params.radius * params.radius) continue;
                stencil.push_back({i, j, k, static_cast<float>(std::exp(-d2 / (2 * params.sigmaP * params.sigmaP)))});
            }
    if (params.method == MeanFieldMethod::Fast && stencil.size() > size_t(params.fastStencilSize)) {
        Ball ball;
        for (const StencilOffset& o : stencil) ball.push_back({o.dx, o.dy, o.dz});
        std::vector<StencilOffset> sample;
        for (const size_t i : isotropicSample(ball, reach, (size_t(params.fastStencilSize) - 6) / 2)) sample.push_back(stencil[i]);
        stencil = sample;
    }
    if (stencil.empty()) throw InputError("mean-field radius gives an empty neighbourhood");
    std::sort(stencil.begin(), stencil.end(),
              [](const StencilOffset& a, const StencilOffset& b) { return std::tie(a.dx, a.dy, a.dz) < std::tie(b.dx, b.dy, b.dz); });
    return stencil;
}

} // namespace vdbpaint::internal
