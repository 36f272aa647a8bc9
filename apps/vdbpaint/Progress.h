#pragma once
// A one-line progress bar on stderr, drawn only when stderr is a terminal; or, given a
// StepProgress, forwarded to it (batch shows a scan's steps on its own bar).
#include <unistd.h>

#include <cstdio>
#include <functional>
#include <string>

namespace vdbpaint::cli {

/// Progress of one step of a scan: the step's name ("fusing", "mean-field"), done of total, detail.
using StepProgress = std::function<void(const std::string& step, size_t done, size_t total, const std::string& extra)>;

class ProgressBar {
public:
    explicit ProgressBar(std::string label, StepProgress forward = {})
        : mLabel(std::move(label)), mForward(std::move(forward)), mEnabled(!mForward && ::isatty(2))
    {
    }
    ~ProgressBar() { finish(); }

    void update(size_t done, size_t total, const std::string& extra = {})
    {
        if (mForward) mForward(mLabel, done, total, extra);
        if (!mEnabled || total == 0) return;
        constexpr int width = 30;
        const int filled = static_cast<int>(width * done / total);
        std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %s\x1b[K", mLabel.c_str(), std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), done, total, extra.c_str());
        std::fflush(stderr);
        mDrawn = true;
    }

    /// Removes the bar from its line, e.g. before a result line is printed.
    void clear()
    {
        if (mDrawn) std::fprintf(stderr, "\r\x1b[K");
        std::fflush(stderr);
        mDrawn = false;
    }

    void finish()
    {
        if (mDrawn) std::fprintf(stderr, "\n");
        mDrawn = false;
    }

private:
    std::string mLabel;
    StepProgress mForward;
    bool mEnabled;
    bool mDrawn = false;
};

} // namespace vdbpaint::cli
