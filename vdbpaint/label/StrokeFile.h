#pragma once
/// @file StrokeFile.h
/// @brief The headless equivalent of touch + voice: a file of strokes, one a line; and the
/// viewer's session log, a superset of it.
///
/// Lines (`#` starts a comment, blank lines are ignored; coordinates in metres, world frame):
/// - `paint <class-id> <radius-m> x y z [x y z ...]`: the surface voxels within radius of the
///   polyline through the points get the user label (eq. 6).
/// - `erase <radius-m> x y z [x y z ...]`: removes user labels within radius of the polyline.
/// - `enclose <class-id> <pose> <fx,fy,cx,cy> <width>x<height> u v u v ...`: a polygon (>= 3
///   points, pixels) in the image of the camera at the pose (a 4x4 camera-to-world file, relative
///   paths resolved against the strokes file's folder, or the 3x4 matrix inline as 12
///   comma-separated numbers, row-major): the paper's enclose gesture (eq. 7-8).
/// - `solve`: run mean-field to convergence here (a replayed session solves where it did; without
///   solve lines, or after strokes that follow the last, `vdbpaint label` solves at the end).
///
/// Session logs (the viewer's `<volume>.session`, docs/formats.md) add these lines, each of
/// which may start with `@<seconds>`, the time since the log began:
/// - `drag <pose> <fx,fy,cx,cy> <W>x<H> <near> <far>`: a brush drag begins, seen from that camera
///   (inline pose; the ray range in metres along the optical axis). The paint, erase and
///   segments lines after it, up to a line of another kind, are one undo step and change only
///   the voxels that camera sees (SurfaceView::visibleVoxels).
/// - `segments <class-id> <id> [<id> ...]`: the snap brush painted these surface segments whole.
/// - `labels i j k <class-id> [i j k <class-id> ...]`: user labels set (0: removed) at these voxels
///   (index space): an undo or redo of an edit made before the last save.
/// - `undo`, `redo`: of the last paint, erase or segments step (enclose is not undoable).
/// - `class <id> <name> <r> <g> <b>`: a class added to the table.
/// - `mode <name>`, `open <file>`, `save <file>` (the undo history ends there), `quit` (the
///   session ended; nothing to recover).

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/scene/ClassTable.h"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace vdbpaint {

/// The largest enclose image side, pixels: the polygon is rasterised at the image's size.
constexpr int kMaxEncloseImageSide = 16384;

/// The first line of a session log; a file that starts with it is read as one (an incomplete
/// last line, a write cut short, is then a bad line).
constexpr const char* kSessionLogHeader = "# vdbpaint session log";

struct Stroke {
    enum class Kind {
        Paint, Erase, Enclose, Solve, ///< strokes; Solve: a marker (replayStrokes, Labeling.h)
        Drag, Segments, Labels,       ///< session logs: user-label edits
        Undo, Redo, AddClass,         ///< session logs: history and class table
        Mode, Open, Save, Quit        ///< session logs: what happened around the edits
    };
    /// A voxel's user label in a Labels line (index space; 0: none).
    struct VoxelLabel {
        std::array<int, 3> ijk{0, 0, 0};
        int32_t label = 0;
        bool operator==(const VoxelLabel& o) const { return ijk == o.ijk && label == o.label; }
    };
    Kind kind = Kind::Paint;
    int classId = 0;                        ///< Paint, Enclose, Segments, AddClass
    double radius = 0.0;                    ///< Paint, Erase; metres, > 0
    std::vector<Eigen::Vector3d> points;    ///< Paint, Erase: polyline, world metres, >= 1 point
    Pose cameraToWorld = Pose::Identity();  ///< Enclose, Drag
    Intrinsics intrinsics;                  ///< Enclose, Drag (with width and height)
    std::vector<Eigen::Vector2d> polygon;   ///< Enclose: pixels, >= 3 points
    double nearDepth = 0.0, farDepth = 0.0; ///< Drag: the ray range, metres along the optical axis
    std::vector<int32_t> segments;          ///< Segments: ids >= 1
    std::vector<VoxelLabel> labels;         ///< Labels
    std::string text;                       ///< AddClass: the name; Mode: the mode; Open, Save: the file
    std::array<uint8_t, 3> color{0, 0, 0};  ///< AddClass
    double time = -1.0;                     ///< `@<seconds>` since the log began; negative: none
    int line = 0;                           ///< line number in its file, for messages
    std::string source;                     ///< its file (or the name given to parseStrokes), for messages
};

/// What a strokes file or session log holds up to its first bad line.
struct StrokeLines {
    std::vector<Stroke> strokes; ///< the lines before the first bad one
    ClassTable classes;          ///< the class table given, with the classes its class lines added
    std::string error;           ///< "<source>:<line>: <problem>" of the first bad line; empty when none
};

/// Parses a strokes file or session log, stopping at its first bad line (unknown keyword, wrong
/// number count, non-numeric or non-finite value, radius <= 0, class id not in the table or not
/// added by a class line before, class 0 painted, unreadable pose, an incomplete last line of a
/// session log). @param source names the input in errors ("<source>:<line>: <problem>");
/// @a baseDir resolves relative pose paths. @throw InputError only when reading fails.
StrokeLines parseStrokeLines(std::istream& in, const std::string& source, const ClassTable& classes,
                             const std::filesystem::path& baseDir);
/// @throw InputError naming the file when it cannot be read.
StrokeLines readStrokeLines(const std::filesystem::path& file, const ClassTable& classes);

/// parseStrokeLines that throws InputError (its error) for a bad line.
std::vector<Stroke> parseStrokes(std::istream& in, const std::string& source, const ClassTable& classes,
                                 const std::filesystem::path& baseDir);
/// @throw InputError naming the file when it cannot be read or a line is bad.
std::vector<Stroke> readStrokeFile(const std::filesystem::path& file, const ClassTable& classes);

/// One line in the format above, without the time and the newline; numbers as the shortest text
/// that reads back exactly (e.g. for simulate-strokes), poses inline.
std::string formatStroke(const Stroke& stroke);

} // namespace vdbpaint
