#pragma once
// A one-line progress bar on stderr, drawn only when stderr is a terminal.
#include <unistd.h>

#include <cstdio>
#include <string>

namespace vdbpaint::cli {

class ProgressBar {
public:
    explicit ProgressBar(std::string label) : mLabel(std::move(label)), mEnabled(::isatty(2)) {}
    ~ProgressBar() { finish(); }

    void update(size_t done, size_t total, const std::string& extra = {})
    {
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
    bool mEnabled;
    bool mDrawn = false;
};

} // namespace vdbpaint::cli
