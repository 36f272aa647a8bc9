#pragma once
// Running vdbpaint-viewer from tests, under Xvfb.
#include "../CliRunner.h"
#include "../session/SessionFixtures.h"

#include <filesystem>
#include <fstream>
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

inline void writePose(const std::filesystem::path& file, const Pose& pose)
{
    std::ofstream out(file);
    const Eigen::Matrix4d m = pose.matrix();
    for (int r = 0; r < 4; ++r) out << m(r, 0) << ' ' << m(r, 1) << ' ' << m(r, 2) << ' ' << m(r, 3) << '\n';
}

/// Saves the slab as slab.vdb in @a dir, then runs a 320x240 viewer on it with @a events (after a
/// camera event that faces the slab's front face) and @a args.
inline CliResult runOnSlab(const std::filesystem::path& dir, const std::string& events, const std::string& args = "")
{
    slabScene().save(dir / "slab.vdb");
    writePose(dir / "front.pose", slabPose());
    writeText(dir / "events.txt", "camera front.pose\n" + events);
    return runViewer(dir, "slab.vdb --size 320x240 --events events.txt " + args);
}

} // namespace vdbpaint::test
