#include "vdbpaint/session/SessionLog.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Stopwatch.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace vdbpaint {

namespace {

/// Whether @a line changes the labels or the class table (what a session must not lose).
bool changesLabels(const Stroke& line)
{
    using K = Stroke::Kind;
    switch (line.kind) {
    case K::Paint:
    case K::Erase:
    case K::Enclose:
    case K::Segments:
    case K::Labels:
    case K::Undo:
    case K::Redo:
    case K::AddClass: return true;
    default: return false;
    }
}

bool sameFile(const std::filesystem::path& a, const std::filesystem::path& b)
{
    std::error_code ec;
    if (std::filesystem::equivalent(a, b, ec)) return true;
    return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

} // namespace

SessionRecovery planRecovery(const StrokeLines& log, const std::filesystem::path& volume)
{
    SessionRecovery found;
    found.error = log.error;
    const std::vector<Stroke>& lines = log.strokes;
    if (lines.empty() || lines.back().kind == Stroke::Kind::Quit) return found;
    // The edits since the last save are what a crash lost; they apply after the last save to
    // this volume, or (saved elsewhere or never) to the volume as the session first opened it.
    size_t afterSave = 0, afterSaveHere = 0;
    for (size_t i = 0; i < lines.size(); ++i)
        if (lines[i].kind == Stroke::Kind::Save) {
            afterSave = i + 1;
            if (sameFile(lines[i].text, volume)) afterSaveHere = i + 1;
        }
    if (std::none_of(lines.begin() + long(afterSave), lines.end(), changesLabels)) return found;
    found.replay.assign(lines.begin() + long(afterSaveHere), lines.end());
    found.carried = lines;
    return found;
}

std::string formatLogLine(const Stroke& line)
{
    return line.time < 0 ? formatStroke(line) : fmt::format("@{:.3f} {}", line.time, formatStroke(line));
}

std::filesystem::path SessionLog::pathFor(const std::filesystem::path& volume) { return volume.string() + ".session"; }

SessionLog::SessionLog(const std::filesystem::path& file, const std::filesystem::path& volume, const std::vector<Stroke>& carried)
    : mFile(file), mStart(std::chrono::steady_clock::now())
{
    for (const Stroke& s : carried) mOffset = std::max(mOffset, s.time);
    writeFileAtomically(file, [&](std::ostream& out) {
        out << kSessionLogHeader << " (docs/formats.md#session-log)\n";
        for (const Stroke& s : carried) out << formatLogLine(s) << '\n';
    });
    mOut = std::fopen(file.c_str(), "ab");
    if (!mOut) throw InputError(fmt::format("{}: cannot append to the session log: {}", file.string(), std::strerror(errno)));
    // Unbuffered: each line goes to the file in one write.
    std::setvbuf(mOut, nullptr, _IONBF, 0);
    Stroke open;
    open.kind = Stroke::Kind::Open;
    open.text = std::filesystem::absolute(volume).string();
    append(open);
}

SessionLog::~SessionLog()
{
    if (mOut) std::fclose(mOut);
}

bool SessionLog::append(const Stroke& line)
{
    Stroke timed = line;
    timed.time = mOffset + secondsSince(mStart);
    const std::string text = formatLogLine(timed) + "\n";
    if (std::fwrite(text.data(), 1, text.size(), mOut) == text.size() && std::fflush(mOut) == 0) return true;
    if (mFailure.empty()) mFailure = fmt::format("{}: could not write the session log: {}", mFile.string(), std::strerror(errno));
    return false;
}

} // namespace vdbpaint
