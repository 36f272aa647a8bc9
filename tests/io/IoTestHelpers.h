#pragma once
// Helpers shared by the reader tests: message checks, small files, reference values.
#include "../TestData.h"

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace vdbpaint::test {

namespace fs = std::filesystem;

/// The message of the @a E that @a f throws; a test failure (and "") when it throws nothing or
/// something else.
template <class E, class F>
std::string messageOf(F&& f)
{
    try {
        f();
    } catch (const E& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "threw the wrong exception type: " << e.what();
        return {};
    }
    ADD_FAILURE() << "did not throw";
    return {};
}

inline void writeText(const fs::path& file, const std::string& text)
{
    std::ofstream(file) << text;
}

/// The first @a bytes bytes of @a from, written to @a to (a truncated copy).
inline void copyPrefix(const fs::path& from, const fs::path& to, size_t bytes)
{
    std::ifstream in(from, std::ios::binary);
    std::vector<char> data(bytes);
    in.read(data.data(), std::streamsize(bytes));
    std::ofstream(to, std::ios::binary).write(data.data(), in.gcount());
}

/// Sixteen numbers from @a file after skipping @a skipLines lines, as a row-major 4x4 matrix.
inline Eigen::Matrix4d readMatrix(const fs::path& file, int skipLines = 0)
{
    std::ifstream in(file);
    std::string line;
    for (int i = 0; i < skipLines; ++i) std::getline(in, line);
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) in >> m(i / 4, i % 4);
    EXPECT_TRUE(in) << file;
    return m;
}

/// Median of the positive values of a CV_32FC1 image, 0 when there are none.
inline float medianValidDepth(const cv::Mat& depth)
{
    std::vector<float> valid;
    for (auto it = depth.begin<float>(); it != depth.end<float>(); ++it)
        if (*it > 0) valid.push_back(*it);
    if (valid.empty()) return 0.0f;
    std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
    return valid[valid.size() / 2];
}

/// True when the string @a s contains @a part (for EXPECT_PRED2).
inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

} // namespace vdbpaint::test
