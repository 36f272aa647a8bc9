#pragma once
/// @file EventScript.h
/// @brief Scripted viewer sessions (`vdbpaint-viewer --events FILE`): user input replayed through
/// the same interactor a mouse drives, for tests, demos and bug reports.
///
/// One event a line, `#` comments, blank lines ignored. Pixels are window pixels, x to the right,
/// y down, (0, 0) the top-left pixel (as in a screenshot):
/// - `class <id>`: choose the current class (must be in the class table).
/// - `paint <x> <y> [<x> <y> ...]`: a left-button drag through the pixels (current class).
/// - `erase <x> <y> [...]`: a right-button drag.
/// - `lasso <x> <y> <x> <y> <x> <y> [...]`: an enclose gesture, a polygon of at least 3 pixels.
/// - `key <name>`: a key press, e.g. `space`, `n`, `bracketright`, `ctrl+z`, `Return`.
/// - `type <text>`: types the characters of @a text (e.g. a new class name after `key ctrl+n`).
/// - `mode annotate|train|predict`.
/// - `display colour|labels|blend|segments|provenance`: what the surface shows (as the keys `c`,
///   `m` and `o` choose it).
/// - `radius <metres>`: the brush radius.
/// - `wait <ms>`: keeps rendering for that long, so propagation and training run.
/// - `screenshot <FILE.png>`: writes the window (relative paths: against the events file's folder).
/// - `camera <pose-file>`: a 4x4 camera-to-world matrix (x right, y down, z forward).
/// - `step [<n>]`, `seek <k>|end`: with `--replay`, @a n events on (negative: back; default 1),
///   or to the state after event @a k (0: the start) or the last.

#include <Eigen/Core>

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace vdbpaint {

struct ScriptEvent {
    enum class Kind { Class, Paint, Erase, Lasso, Key, Type, Mode, Display, Radius, Wait, Screenshot, Camera, Step, Seek };
    Kind kind = Kind::Wait;
    int classId = 0;                      ///< Class
    std::vector<Eigen::Vector2d> pixels;  ///< Paint, Erase, Lasso
    std::string text;                     ///< Key (name), Type, Mode (name), Display (name)
    double value = 0.0;                   ///< Radius (metres), Wait (ms), Step (events), Seek (event; -1: the end)
    std::filesystem::path file;           ///< Screenshot, Camera (resolved against the file's folder)
    int line = 0;
    std::string source;                   ///< the script's file, for messages
};

/// The longest `wait`, ms: an hour (a script is a test or a demo, not a timer).
constexpr double kMaxWaitMs = 3.6e6;

/// @param source names the input in errors ("<source>:<line>: <problem>").
/// @throw InputError for an unknown event, a wrong number of values, a non-numeric or negative
/// value, a lasso with fewer than 3 points, an unknown mode or display.
std::vector<ScriptEvent> parseEventScript(std::istream& in, const std::string& source, const std::filesystem::path& baseDir);
/// @throw InputError naming the file when it cannot be read or a line is bad.
std::vector<ScriptEvent> readEventScript(const std::filesystem::path& file);

} // namespace vdbpaint
