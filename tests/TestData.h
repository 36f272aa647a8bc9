#pragma once
// Locating the shared data folder for tests: when it is missing, tests skip with one line, except under
// CI=true, where a missing data folder is a failure.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace vdbpaint::test {

/// The source tree, the vdbpaint CLI and (when built) vdbpaint-viewer. Defined in the TestPaths.cpp
/// CMake generates, so that no other test object depends on where the tree or the build is.
std::filesystem::path sourceDir();
std::string cliPath();
std::string viewerPath();
inline std::filesystem::path sharedData() { return sourceDir() / ".." / "shared" / "data"; }

inline bool inCi()
{
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

/// A fresh temporary folder, removed when the object goes.
struct TempDir {
    std::filesystem::path path;
    TempDir()
    {
        path = std::filesystem::temp_directory_path() /
               ("vdbpaint-test-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
};

/// Runs a shell command, returns its exit status.
inline int run(const std::string& cmd)
{
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

} // namespace vdbpaint::test

/// Skips (or, under CI=true, fails) the current test when data set @a sub of the shared data folder is missing.
#define VDBPAINT_REQUIRE_DATA(sub)                                                                  \
    do {                                                                                            \
        if (!std::filesystem::exists(::vdbpaint::test::sharedData() / (sub))) {                     \
            if (::vdbpaint::test::inCi()) FAIL() << "CI=true but ../shared/data/" << (sub) << " is missing"; \
            GTEST_SKIP() << "../shared/data/" << (sub) << " not found; skipping";                  \
        }                                                                                           \
    } while (0)

/// Skips (or, under CI=true, fails) the current test when program @a tool, from Debian package
/// @a package (which python_free_scripts/test.sh installs), is not on the PATH.
#define VDBPAINT_REQUIRE_TOOL(tool, package)                                                        \
    do {                                                                                            \
        if (::vdbpaint::test::run(std::string("command -v ") + (tool) + " >/dev/null 2>&1") != 0) { \
            if (::vdbpaint::test::inCi()) FAIL() << "CI=true but " << (tool) << " (Debian package " << (package) << ") is missing"; \
            GTEST_SKIP() << (tool) << " not found (apt-get install " << (package) << "); skipping"; \
        }                                                                                           \
    } while (0)
