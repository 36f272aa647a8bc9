#pragma once
/// @file SyntheticScene.h
/// @brief The built-in synthetic sample: a procedural indoor scene rendered into an RGB-D sequence
/// with ground-truth labels, in the 7-Scenes layout the readers accept.
///
/// @code
/// auto scene = sample::SyntheticScene::builtin();          // or ::load("samples/room.json")
/// sample::SampleOptions opts;                              // 60 frames, 320x240, seed 1, noise on
/// sample::writeSampleSequence(scene, "out/sample-seq", opts);
/// @endcode
///
/// Scene description (JSON, world frame z up, metres; see samples/room.json):
/// - "classes": [{"id", "name", "color": [r,g,b]}] - the scene's ClassTable: ids 0..255, id 0 is
///   background (no surface) and must be listed, names are unique single words, colours 0-255
///   (for label visualisation).
/// - "primitives": objects, each with "type", "class" (a class id > 0), "instance" (> 0),
///   "color" (0-255 RGB albedo) and optionally "texture" (default plain):
///   - "box":      "min": [x,y,z], "max": [x,y,z] (axis-aligned)
///   - "sphere":   "center": [x,y,z], "radius"
///   - "cylinder": "center": [x,y], "radius", "zmin", "zmax" (vertical, capped)
///   - "plane":    "axis": "x"|"y"|"z", "offset", "min": [a,b], "max": [a,b] (an axis-aligned
///                 rectangle at axis = offset; a,b are the other two coordinates in x,y,z order)
///   Textures: {"type": "plain"}, {"type": "checker", "scale" (cell, m), "color2"},
///   {"type": "stripes", "axis", "period" (m, one pair of stripes), "color2"},
///   {"type": "noise", "scale" (feature size, m), "amplitude" (relative, 0-1)}.
/// - "camera_path" (optional): {"center": [x,y], "radius", "height", "height_variation",
///   "target": [x,y,z]}, the orbit cameraPath() follows; defaults are the room's.
///
/// Sequence written by writeSampleSequence() into a folder:
/// - frame-NNNNNN.color.png    8-bit RGB
/// - frame-NNNNNN.depth.png    16-bit, millimetres along the optical axis, 0 = invalid
/// - frame-NNNNNN.pose.txt     4x4 camera-to-world, row-major, metres (x right, y down, +z forward)
/// - frame-NNNNNN.label.png    16-bit class id per pixel, 0 = no surface
/// - frame-NNNNNN.instance.png 16-bit instance id per pixel, 0 = no surface
/// - camera-intrinsics.txt     3x3 K; classes.txt: the class table (ClassTable::toText(), which
///                             ClassTable::read() reads)
/// Labels and instances are ground truth of the surface each pixel sees; they do not follow the
/// depth dropouts of the noise model.

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/scene/ClassTable.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace vdbpaint::sample {

/// A change of the scene's "camera_path" orbit, for a second rendering of the same scene from
/// other viewpoints.
struct OrbitChange {
    double radiusScale = 1.0;  ///< orbit radius factor, > 0
    double heightOffset = 0.0; ///< added to the camera height, metres
    double phaseDegrees = 0.0; ///< angle of the first frame on the orbit, degrees
};

struct SampleOptions {
    int frames = 60;
    int width = 320, height = 240;
    uint64_t seed = 1; ///< noise seed; each frame draws from its own generator seeded by (seed, frame)
    bool noise = true; ///< apply the Kinect-like depth noise model (else depth is exact)
    OrbitChange orbit; ///< the camera path: the scene's orbit, changed by this
};

/// One rendered view. All images have the intrinsics' size.
struct RenderedFrame {
    cv::Mat depth;      ///< CV_32FC1 metres along the optical axis, 0 = invalid; noisy when noise is on
    cv::Mat cleanDepth; ///< CV_32FC1 exact analytic depth, 0 where no surface
    cv::Mat color;      ///< CV_8UC3 RGB
    cv::Mat label;      ///< CV_16UC1 class id, 0 = no surface
    cv::Mat instance;   ///< CV_16UC1 instance id, 0 = no surface
};

namespace internal {
struct SceneData;
}

/// An immutable set of analytic primitives with classes, instances and procedural textures.
/// Cheap to copy (shares its data); safe to render from several threads.
class SyntheticScene {
public:
    /// Parses a scene description. @a what (usually the file name) starts every error message.
    /// @throw InputError for invalid JSON, an unknown primitive or texture type, a missing or
    /// invalid field (naming the primitive index), or an undeclared class.
    static SyntheticScene fromJson(const std::string& text, const std::string& what);
    /// @throw InputError naming @a file when it cannot be read or is not a valid description.
    static SyntheticScene load(const std::filesystem::path& file);
    /// The room of builtinRoomJson() (samples/room.json).
    static SyntheticScene builtin();

    struct Hit {
        double distance;        ///< ray parameter: point = origin + distance * dir (metres for a unit dir)
        Eigen::Vector3d point;  ///< world coordinates
        Eigen::Vector3d normal; ///< unit, facing the ray origin
        Eigen::Vector3f rgb;    ///< textured albedo with fixed, view-independent shading, 0..1
        int classId, instanceId;
    };
    /// The nearest surface along origin + t * dir, t > 0; @a dir need not be unit length.
    std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;

    /// Renders one view. With @a noise, depth follows the Kinect-like model of SensorNoise.h, drawn
    /// from @a rng; without, depth equals cleanDepth and @a rng is not used. Colour, labels and
    /// instances are always exact. @throw InputError for invalid intrinsics.
    RenderedFrame render(const Intrinsics& intrinsics, const Pose& cameraToWorld, bool noise,
                         std::mt19937_64& rng) const;

    /// @a frames poses (camera-to-world) on one orbit around the scene's "camera_path" centre,
    /// looking at its target, with a gentle height wave; @a change scales, lifts or turns the orbit.
    std::vector<Pose> cameraPath(int frames, const OrbitChange& change = {}) const;

    /// The scene's classes, including 0 = background.
    const ClassTable& classes() const;

private:
    explicit SyntheticScene(std::shared_ptr<const internal::SceneData> data) : mData(std::move(data)) {}
    std::shared_ptr<const internal::SceneData> mData;
};

/// The built-in room description: the text of samples/room.json, embedded at configure time.
const std::string& builtinRoomJson();

/// Kinect-like intrinsics scaled to @a width x @a height: fx = fy = width * 585 / 640,
/// cx = width / 2, cy = height / 2.
Intrinsics sampleIntrinsics(int width, int height);

/// Frame @a index (0-based) of the sequence writeSampleSequence() writes for @a opts, in memory:
/// the same images, plus the noise-free depth. @throw InputError for invalid options or index.
RenderedFrame renderSampleFrame(const SyntheticScene& scene, const SampleOptions& opts, int index);

/// Renders opts.frames views along scene.cameraPath() and writes the sequence into @a dir
/// (created if needed; frame-NNNNNN.* files already there are removed first, so a shorter run
/// leaves no stale frames). Frames render in
/// parallel; @a progress, if set, is called with the number of frames done, one call at a time.
/// @throw InputError for invalid options or when a file cannot be written (naming it).
void writeSampleSequence(const SyntheticScene& scene, const std::filesystem::path& dir, const SampleOptions& opts,
                         const std::function<void(int framesDone)>& progress = {});

} // namespace vdbpaint::sample
