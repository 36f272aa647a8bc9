#include "Commands.h"
#include "../common/CliChecks.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/render/ImageOutput.h"
#include "vdbpaint/render/RayCaster.h"

#include <fmt/format.h>

#include <cstdio>
#include <memory>

namespace vdbpaint::cli {

namespace {

/// Checks every image output before the scene is loaded: kinds, folders, none of them an input.
void checkRenderOutputs(const std::string& color, const std::string& depth, const std::string& normals,
                        const std::string& labels, const std::vector<std::filesystem::path>& inputs)
{
    const std::vector<std::string> image = {".png", ".jpg", ".jpeg"};
    if (!color.empty()) checkOutputPath(color, image, inputs);
    if (!depth.empty()) checkOutputPath(depth, {".exr"}, inputs);
    if (!normals.empty()) checkOutputPath(normals, image, inputs);
    if (!labels.empty()) checkOutputPath(labels, image, inputs);
    checkDistinctOutputs({color, depth, normals, labels});
}

} // namespace

void addRenderCommand(CLI::App& app)
{
    struct Args {
        std::string input, pose, intrinsics, camera, size = "640x480", color, depth, normals, labels;
        double minDepth = 0.1, maxDepth = 10.0;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("render", "Ray-cast a scene from a camera pose into colour, depth, normal and label images");
    cmd->add_option("SCENE", args->input, "Scene volume")->required();
    cmd->add_option("--pose", args->pose, "Camera-to-world 4x4 matrix file (7-Scenes pose.txt)")->required();
    cmd->add_option("--intrinsics", args->intrinsics, "fx,fy,cx,cy in pixels");
    cmd->add_option("--camera", args->camera, "Intrinsics preset: primesense or kinect (default kinect)");
    cmd->add_option("--size", args->size, "Image size WxH")->capture_default_str();
    cmd->add_option("-o,--output", args->color, "Colour image (.png)");
    cmd->add_option("--depth", args->depth, "Depth image, 32-bit float OpenEXR in metres (.exr)");
    cmd->add_option("--normals", args->normals, "World-normal image (.png)");
    cmd->add_option("--labels", args->labels, "Label-colour image (.png)");
    cmd->add_option("--min-depth", args->minDepth, "Nearest surface to show, metres")->check(nonNegative())->capture_default_str();
    cmd->add_option("--max-depth", args->maxDepth, "Farthest surface to show, metres")->check(positive())->capture_default_str();
    cmd->callback([args] {
        if (args->color.empty() && args->depth.empty() && args->normals.empty() && args->labels.empty())
            throw InputError("render: give at least one of -o, --depth, --normals, --labels");
        Intrinsics k = !args->intrinsics.empty() ? parseIntrinsics(args->intrinsics) : cameraPreset(args->camera.empty() ? "kinect" : args->camera);
        int w = 0, h = 0;
        char x = 0;
        if (std::sscanf(args->size.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w <= 0 || h <= 0 || w > 16384 || h > 16384)
            throw InputError(fmt::format("--size: expected WxH, got '{}'", args->size));
        k.width = w;
        k.height = h;
        // Per pixel: colour, normal and label images (3 bytes each), depth (4) and the ray's hit.
        requireMemory(double(w) * double(h) * 40.0, fmt::format("a {}x{} render", w, h), "give a smaller --size");
        checkRenderOutputs(args->color, args->depth, args->normals, args->labels, {args->input, args->pose});
        const Pose pose = readPoseFile(args->pose);
        const Scene scene = Scene::load(args->input);
        const RenderedView view = rayCast(scene, k, pose, scene.label.get(), RayCastOptions{args->minDepth, args->maxDepth});
        if (!args->color.empty()) writeImage(args->color, view.color);
        if (!args->depth.empty()) writeDepth(args->depth, view.depth);
        if (!args->normals.empty()) writeImage(args->normals, view.normal);
        if (!args->labels.empty()) writeImage(args->labels, view.label);
        fmt::print("rendered {}x{}: {} pixels see the surface\n", w, h, cv::countNonZero(view.depth));
    });
}

} // namespace vdbpaint::cli
