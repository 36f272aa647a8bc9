#pragma once
/// @file SequenceReader.h
/// @brief RGB-D sequence readers, one per on-disk layout, chosen by a table.
///
/// @code
/// SequenceOptions opts;                       // auto-detect the layout
/// auto seq = openSequence("data/7scenes-redkitchen", opts);
/// for (size_t i = 0; i < seq->size(); ++i) {
///     RgbdFrame f = seq->read(i);              // throws FrameError for a damaged frame
/// }
/// @endcode
///
/// Layouts (docs/formats.md gives depth scale, invalid value and pose direction):
/// (the pose files are optional: without them hasPoses() is false and the poses are to be tracked)
/// - "7scenes":  frame-NNNNNN.depth.{png|exr}, frame-NNNNNN.color.{jpg|png} (optional),
///               frame-NNNNNN.pose.txt (camera-to-world, row-major 4x4), camera-intrinsics.txt
///               (3x3 K; without it the "kinect" preset). Frames ordered by NNNNNN. PNG depth in mm.
/// - "redwood":  ICL-NUIM / Redwood / Open3D: depth/, image/ or color/ (paired by sorted name),
///               trajectory.log (per frame "id id id+1" and a camera-to-world 4x4); frames =
///               min(depth images, trajectory entries). Intrinsics default "primesense". PNG depth in mm.
/// - "tum":      TUM RGB-D: rgb.txt, depth.txt ("timestamp file"), groundtruth.txt
///               ("timestamp tx ty tz qx qy qz qw", camera-to-world). Each depth frame takes the
///               nearest colour and pose within 0.02 s; frames lacking either are dropped with one
///               warning. Intrinsics default 525, 525, 319.5, 239.5 (TUM's ROS default). PNG scale 5000.
/// Depth PNGs are 16-bit, 0 and 65535 = invalid; depth EXRs are float metres (0, negative, inf,
/// NaN = invalid); see DepthImage.h. Intrinsics sizes always come from the depth image.
///
/// Readers list their files when opened and read images and poses only in read(), so a damaged
/// frame costs only that frame. read() keeps no state: calling it concurrently from several
/// threads (on any indices) is safe.

#include "vdbpaint/io/RgbdFrame.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vdbpaint {

struct SequenceOptions {
    std::string format;                   ///< "" = detect from the folder, else a name in sequenceFormats()
    std::optional<Intrinsics> intrinsics; ///< overrides the layout's intrinsics, pixels (size from the images)
    std::optional<double> depthScale;     ///< overrides the PNG depth units: stored value / scale = metres (> 0)
};

class SequenceReader {
public:
    virtual ~SequenceReader() = default;
    /// The layout's name in sequenceFormats().
    virtual std::string format() const = 0;
    /// Number of frames (at least 1 for a reader from openSequence).
    virtual size_t size() const = 0;
    /// Reads frame @a index (0-based position in the sequence). Thread-safe.
    /// @throw FrameError naming the file for an unreadable image, a size mismatch or a bad pose
    ///        (a non-finite or non-rigid pose names the pose file, or trajectory.log and the entry).
    /// @throw std::out_of_range for @a index >= size().
    virtual RgbdFrame read(size_t index) const = 0;
    /// A short name for frame @a index (its depth file), for messages.
    virtual std::string frameName(size_t index) const = 0;
    /// False for a sequence stored without camera poses (a 7-Scenes layout without pose files, TUM
    /// without groundtruth.txt, a Redwood folder without trajectory.log): read() then gives the
    /// identity pose, and the poses are to be tracked (track/TrackedFusion.h).
    virtual bool hasPoses() const { return true; }
    /// The capture time of frame @a index in seconds, where the layout records one (TUM).
    virtual std::optional<double> timestamp(size_t /*index*/) const { return std::nullopt; }
};

/// One row of the format table.
struct SequenceFormat {
    std::string name;
    std::string description;
    bool (*detect)(const std::filesystem::path& dir);
    std::unique_ptr<SequenceReader> (*open)(const std::filesystem::path& dir, const SequenceOptions& opts);
};

/// The table of known layouts, in detection order.
const std::vector<SequenceFormat>& sequenceFormats();

/// Opens the sequence in @a dir with the layout named in @a opts.format, or else the first in the
/// table whose detect() accepts the folder.
/// @throw InputError naming the folder when it is missing or not a folder, no layout matches, or the
///        layout yields no frames; naming the file for an unreadable list/trajectory/intrinsics
///        file; listing the known names for an unknown opts.format.
std::unique_ptr<SequenceReader> openSequence(const std::filesystem::path& dir, const SequenceOptions& opts = {});

} // namespace vdbpaint
