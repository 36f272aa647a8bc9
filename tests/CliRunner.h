#pragma once
// Running the vdbpaint CLI from tests: exit status, stdout and (capped) stderr.
#include "TestData.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

namespace vdbpaint::test {

inline constexpr size_t kStderrCap = 64 * 1024;

inline std::string readText(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void writeText(const std::filesystem::path& file, const std::string& text)
{
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
}

inline std::string quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

struct CliResult {
    int rc = -1;       ///< exit status; 141 when killed by SIGPIPE after stderr passed the cap
    std::string out;   ///< all of stdout
    std::string err;   ///< stderr, at most kStderrCap bytes
    bool errCapped() const { return err.size() >= kStderrCap; }
    std::string all() const { return out + err.substr(0, 2000); }
    /// The last non-empty line of stdout.
    std::string lastLine() const
    {
        std::istringstream in(out);
        std::string last;
        for (std::string line; std::getline(in, line);)
            if (!line.empty()) last = line;
        return last;
    }
};

/// Runs `vdbpaint ARGS` in folder @a cwd; stdout and stderr land in files there (prefix @a tag).
/// stderr goes through `head -c 64K`, which then closes the pipe: a runaway message kills the
/// command with SIGPIPE instead of filling the disk. @a ulimit, if not empty, are arguments of
/// the shell's ulimit for the command alone (e.g. "-v 400000" for memory, "-f 8" for file size).
inline CliResult runCliUnder(const std::string& ulimit, const std::filesystem::path& cwd, const std::string& args,
                             const std::string& tag = "cli")
{
    const std::filesystem::path out = cwd / (tag + ".out.txt"), err = cwd / (tag + ".err.txt"), rc = cwd / (tag + ".rc.txt");
    const std::string limit = ulimit.empty() ? "" : "ulimit " + ulimit + " && ";
    const std::string cmd = "cd " + quote(cwd) + " && { (" + limit + quote(cliPath()) + " " + args + " 2>&1 >" +
                            quote(out) + "); echo $? >" + quote(rc) + "; } | head -c " + std::to_string(kStderrCap) +
                            " >" + quote(err);
    CliResult r;
    if (run(cmd) != 0) {
        ADD_FAILURE() << "shell failed: " << cmd;
        return r;
    }
    r.rc = std::stoi(readText(rc));
    r.out = readText(out);
    r.err = readText(err);
    return r;
}

/// runCliUnder without a limit, or (@a memoryLimitKiB > 0) under ulimit -v.
inline CliResult runCli(const std::filesystem::path& cwd, const std::string& args, const std::string& tag = "cli", long memoryLimitKiB = 0)
{
    return runCliUnder(memoryLimitKiB > 0 ? "-v " + std::to_string(memoryLimitKiB) : "", cwd, args, tag);
}

/// The temporary files (AtomicFile's `.tmp-<pid>` names) a command left in  dir.
inline size_t temporariesIn(const std::filesystem::path& dir)
{
    size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.path().filename().string().find(".tmp-") != std::string::npos;
    return n;
}

} // namespace vdbpaint::test
