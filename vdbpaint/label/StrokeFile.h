#pragma once
/// @file StrokeFile.h
/// @brief The headless equivalent of touch + voice: a file of strokes, one a line.
///
/// Lines (`#` starts a comment, blank lines are ignored; coordinates in metres, world frame):
/// - `paint <class-id> <radius-m> x y z [x y z ...]`: the surface voxels within radius of the
///   polyline through the points get the user label (eq. 6).
/// - `erase <radius-m> x y z [x y z ...]`: removes user labels within radius of the polyline.
/// - `enclose <class-id> <pose-file> <fx,fy,cx,cy> <width>x<height> u v u v ...`: a polygon (>= 3
///   points, pixels) in the image of the camera at the pose (a 4x4 camera-to-world file, relative
///   paths resolved against the strokes file's folder): the paper's enclose gesture (eq. 7-8).
/// - `solve`: run mean-field to convergence here (a replayed session solves where it did; without
///   solve lines, or after strokes that follow the last, `vdbpaint label` solves at the end).

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/scene/ClassTable.h"

#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace vdbpaint {

/// The largest enclose image side, pixels: the polygon is rasterised at the image's size.
constexpr int kMaxEncloseImageSide = 16384;

struct Stroke {
    enum class Kind { Paint, Erase, Enclose, Solve }; ///< Solve: a marker (replayStrokes, Labeling.h)
    Kind kind = Kind::Paint;
    int classId = 0;                        ///< Paint, Enclose
    double radius = 0.0;                    ///< Paint, Erase; metres, > 0
    std::vector<Eigen::Vector3d> points;    ///< Paint, Erase: polyline, world metres, >= 1 point
    Pose cameraToWorld = Pose::Identity();  ///< Enclose
    Intrinsics intrinsics;                  ///< Enclose (with width and height)
    std::vector<Eigen::Vector2d> polygon;   ///< Enclose: pixels, >= 3 points
    int line = 0;                           ///< line number in its file, for messages
    std::string source;                     ///< its file (or the name given to parseStrokes), for messages
};

/// Parses a strokes file. Every class id must be in @a classes and not 0 (0 means "no user label").
/// @param source names the input in errors ("<source>:<line>: <problem>"); @a baseDir resolves
/// relative pose paths. @throw InputError for any bad line (unknown keyword, wrong number count,
/// non-numeric or non-finite value, radius <= 0, class id not in the table, unreadable pose).
std::vector<Stroke> parseStrokes(std::istream& in, const std::string& source, const ClassTable& classes,
                                 const std::filesystem::path& baseDir);
/// @throw InputError naming the file when it cannot be read or a line is bad.
std::vector<Stroke> readStrokeFile(const std::filesystem::path& file, const ClassTable& classes);

/// One paint, erase or solve line in the format above, without the newline; numbers as the shortest text
/// that reads back exactly (e.g. for simulate-strokes). @throw InputError for enclose
/// strokes, which refer to a pose file.
std::string formatStroke(const Stroke& stroke);

} // namespace vdbpaint
