#pragma once
// Options shared by the commands that read an RGB-D sequence (fuse, accuracy, vdbpaint-viewer --sequence).
#include "../common/CliChecks.h"
#include "vdbpaint/core/Camera.h"
#include "vdbpaint/io/SequenceReader.h"

#include <CLI/CLI.hpp>

#include <string>

namespace vdbpaint::cli {

struct SequenceArgs {
    std::string dir;
    std::string format;
    std::string intrinsics;
    std::string camera;
    double depthScale = 0.0;
    std::string frames;

    /// @a dirOption "SEQ_DIR" makes the folder a required positional; an option name such as
    /// "--sequence" makes it optional.
    void add(CLI::App& cmd, const std::string& dirOption = "SEQ_DIR")
    {
        CLI::Option* d = cmd.add_option(dirOption, dir, "Folder of the RGB-D sequence");
        if (dirOption.rfind("-", 0) != 0) d->required();
        cmd.add_option("--format", format, "Layout: 7scenes, redwood (ICL-NUIM/Open3D), tum (default: detected)");
        cmd.add_option("--intrinsics", intrinsics, "Depth camera fx,fy,cx,cy in pixels (overrides the layout's)");
        cmd.add_option("--camera", camera, "Intrinsics preset: primesense (525,525,319.5,239.5), kinect (585,585,320,240)");
        cmd.add_option("--depth-scale", depthScale, "PNG depth units per metre (default: 1000, TUM 5000)")->check(positive());
        cmd.add_option("--frames", frames, "FIRST:LAST:STEP, LAST exclusive (default: all)");
    }

    SequenceOptions options() const
    {
        SequenceOptions o;
        o.format = format;
        if (!intrinsics.empty()) o.intrinsics = parseIntrinsics(intrinsics);
        else if (!camera.empty()) o.intrinsics = cameraPreset(camera);
        if (depthScale > 0) o.depthScale = depthScale;
        return o;
    }
};

} // namespace vdbpaint::cli
