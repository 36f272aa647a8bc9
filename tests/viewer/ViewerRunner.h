#pragma once
// Running vdbpaint-viewer from tests, under Xvfb.
#include "../CliRunner.h"

#include <filesystem>
#include <string>

namespace vdbpaint::test {

/// Runs `xvfb-run -a vdbpaint-viewer ARGS` in @a cwd; stdout and stderr together.
inline CliResult runViewer(const std::filesystem::path& cwd, const std::string& args)
{
    const std::filesystem::path out = cwd / "viewer.out.txt";
    CliResult r;
    r.rc = run("cd " + quote(cwd) + " && xvfb-run -a " + quote(viewerPath()) + " " + args + " >" + quote(out) + " 2>&1");
    r.out = readText(out);
    return r;
}

} // namespace vdbpaint::test
