#include "vdbpaint/session/EventScript.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"
#include "vdbpaint/render/DisplayMode.h"
#include "vdbpaint/session/SessionMode.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace vdbpaint {

namespace {

double number(const std::string& word, const std::string& where)
{
    size_t used = 0;
    double v = 0;
    try {
        v = std::stod(word, &used);
    }
    catch (const std::exception&) {
        used = 0;
    }
    if (used != word.size() || !std::isfinite(v)) throw InputError(fmt::format("{}: '{}' is not a number", where, word));
    return v;
}

/// `step [<n>]` (default 1, negative: back) or `seek <k>|end` (end: -1).
void parseReplayEvent(const std::string& keyword, const std::vector<std::string>& args, const std::string& where, ScriptEvent& e)
{
    const bool seek = keyword == "seek";
    if (args.size() > 1 || (seek && args.empty()))
        throw InputError(fmt::format("{}: '{}' takes {}", where, keyword, seek ? "an event number or 'end'" : "at most one count"));
    e.kind = seek ? ScriptEvent::Kind::Seek : ScriptEvent::Kind::Step;
    if (seek && args[0] == "end") {
        e.value = -1.0;
        return;
    }
    e.value = args.empty() ? 1.0 : number(args[0], where);
    if (e.value != std::floor(e.value) || std::abs(e.value) > 1e9 || (seek && e.value < 0))
        throw InputError(fmt::format("{}: '{}' needs a whole number{}", where, keyword, seek ? " >= 0 or 'end'" : ""));
}

} // namespace

std::vector<ScriptEvent> parseEventScript(std::istream& in, const std::string& source, const std::filesystem::path& baseDir)
{
    using Kind = ScriptEvent::Kind;
    std::vector<ScriptEvent> events;
    skipByteOrderMark(in);
    int lineNo = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNo;
        if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
        std::istringstream words(line);
        std::string keyword;
        if (!(words >> keyword)) continue;
        const std::string where = fmt::format("{}:{}", source, lineNo);
        std::vector<std::string> args;
        for (std::string w; words >> w;) args.push_back(w);
        ScriptEvent e;
        e.line = lineNo;
        e.source = source;
        const auto expect = [&](size_t n) {
            if (args.size() != n)
                throw InputError(fmt::format("{}: '{}' takes {} value{}, got {}", where, keyword, n, n == 1 ? "" : "s", args.size()));
        };
        if (keyword == "class") {
            expect(1);
            e.kind = Kind::Class;
            const double id = number(args[0], where);
            if (id < 1 || id > 255 || id != std::floor(id)) throw InputError(fmt::format("{}: class id must be 1..255", where));
            e.classId = static_cast<int>(id);
        }
        else if (keyword == "paint" || keyword == "erase" || keyword == "lasso") {
            e.kind = keyword == "paint" ? Kind::Paint : keyword == "erase" ? Kind::Erase : Kind::Lasso;
            if (args.empty() || args.size() % 2 != 0)
                throw InputError(fmt::format("{}: '{}' takes pixel pairs x y, got {} values", where, keyword, args.size()));
            for (size_t i = 0; i < args.size(); i += 2) e.pixels.emplace_back(number(args[i], where), number(args[i + 1], where));
            if (e.kind == Kind::Lasso && e.pixels.size() < 3) throw InputError(fmt::format("{}: a lasso needs at least 3 points", where));
        }
        else if (keyword == "key") {
            expect(1);
            e.kind = Kind::Key;
            e.text = args[0];
        }
        else if (keyword == "type") {
            if (args.empty()) throw InputError(fmt::format("{}: 'type' needs text", where));
            e.kind = Kind::Type;
            for (size_t i = 0; i < args.size(); ++i) e.text += (i ? " " : "") + args[i];
        }
        else if (keyword == "mode" || keyword == "display") {
            expect(1);
            e.kind = keyword == "mode" ? Kind::Mode : Kind::Display;
            try {
                if (e.kind == Kind::Mode) parseMode(args[0]);
                else parseDisplayMode(args[0]);
            }
            catch (const InputError& err) {
                throw InputError(fmt::format("{}: {}", where, err.what()));
            }
            e.text = args[0];
        }
        else if (keyword == "radius" || keyword == "wait") {
            expect(1);
            e.kind = keyword == "radius" ? Kind::Radius : Kind::Wait;
            e.value = number(args[0], where);
            if (e.kind == Kind::Radius ? !(e.value > 0) : !(e.value >= 0 && e.value <= kMaxWaitMs))
                throw InputError(fmt::format("{}: '{}' must be {}", where, keyword,
                                             e.kind == Kind::Radius ? "positive" : fmt::format("0 to {:.0f} ms", kMaxWaitMs)));
        }
        else if (keyword == "screenshot" || keyword == "camera") {
            expect(1);
            e.kind = keyword == "screenshot" ? Kind::Screenshot : Kind::Camera;
            const std::filesystem::path p(args[0]);
            e.file = p.is_absolute() ? p : baseDir / p;
        }
        else if (keyword == "step" || keyword == "seek")
            parseReplayEvent(keyword, args, where, e);
        else
            throw InputError(fmt::format("{}: unknown event '{}' (class, paint, erase, lasso, key, type, mode, display, "
                                         "radius, wait, screenshot, camera, step, seek)",
                                         where, keyword));
        events.push_back(std::move(e));
    }
    return events;
}

std::vector<ScriptEvent> readEventScript(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot read the events file", file.string()));
    return parseEventScript(in, file.string(), file.parent_path());
}

} // namespace vdbpaint
