#include "vdbpaint/fusion/SequenceFusion.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <sstream>

namespace vdbpaint {

std::vector<size_t> FrameRange::indices(size_t size) const
{
    std::vector<size_t> out;
    for (size_t i = first; i < std::min(last, size); i += step) out.push_back(i);
    return out;
}

FrameRange parseFrameRange(const std::string& text)
{
    FrameRange r;
    if (text.empty()) return r;
    std::vector<std::string> parts;
    std::stringstream ss(text);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    if (!text.empty() && text.back() == ':') parts.push_back("");
    const auto number = [&](const std::string& s, size_t fallback) -> size_t {
        if (s.empty()) return fallback;
        size_t pos = 0;
        long long v = -1;
        try {
            v = std::stoll(s, &pos);
        } catch (...) {
        }
        if (pos != s.size() || v < 0)
            throw InputError(fmt::format("--frames: '{}' is not FIRST:LAST:STEP (non-negative integers)", text));
        return static_cast<size_t>(v);
    };
    if (parts.size() < 2 || parts.size() > 3)
        throw InputError(fmt::format("--frames: '{}' is not FIRST:LAST:STEP", text));
    r.first = number(parts[0], 0);
    r.last = number(parts[1], r.last);
    if (parts.size() == 3) r.step = number(parts[2], 1);
    if (r.step == 0) throw InputError(fmt::format("--frames: step must be at least 1 in '{}'", text));
    if (r.last <= r.first) throw InputError(fmt::format("--frames: LAST must be greater than FIRST in '{}'", text));
    return r;
}

double SequenceFusionReport::medianIntegrationMs() const
{
    if (integrationMs.empty()) return 0.0;
    std::vector<double> v = integrationMs;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

void skipDamagedFrame(const std::string& message, bool strict, std::vector<std::string>& skipped)
{
    if (strict) throw FrameError(fmt::format("{} (--strict: stopping, nothing written)", message));
    spdlog::warn("skipping frame: {}", message);
    skipped.push_back(message);
}

SequenceFusionReport fuseSequence(const SequenceReader& sequence, const FrameRange& range, TsdfIntegrator& integrator,
                                  bool strict, const FusionProgress& progress, const FrameObserver& observe)
{
    const std::vector<size_t> frames = range.indices(sequence.size());
    if (frames.empty())
        throw InputError(fmt::format("--frames selects no frames (the sequence has {})", sequence.size()));
    SequenceFusionReport report;
    // Each frame is read (its images decoded side by side), then integrated, with nothing else
    // running, so integrationMs times the integration alone (docs/performance.md, fusion).
    for (size_t n = 0; n < frames.size(); ++n) {
        double ms = -1.0;
        try {
            const RgbdFrame frame = sequence.read(frames[n]);
            if (observe) observe(frame);
            const auto t0 = std::chrono::steady_clock::now();
            const IntegrationStats stats = integrator.integrate(frame);
            ms = millisecondsSince(t0);
            if (stats.voxelsUpdated == 0) {
                ++report.withoutDepth;
                ms = -1.0;
                throw FrameError(fmt::format("{}: no valid depth within the fusion range: nothing fused", frame.name));
            }
            spdlog::debug("{}: {} leaves ({} new, {} bricks), {} voxels updated, {:.2f} ms", frame.name, stats.leaves,
                          stats.newLeaves, stats.bricks, stats.voxelsUpdated, ms);
            report.integrationMs.push_back(ms);
            ++report.fused;
        } catch (const FrameError& e) {
            skipDamagedFrame(e.what(), strict, report.skipped);
        }
        if (progress) progress(n + 1, frames.size(), ms);
    }
    const auto t0 = std::chrono::steady_clock::now();
    integrator.flush();
    report.flushMs = millisecondsSince(t0);
    return report;
}

} // namespace vdbpaint
