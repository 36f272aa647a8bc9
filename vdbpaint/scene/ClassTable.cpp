#include "vdbpaint/scene/ClassTable.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"
#include "vdbpaint/core/Palette.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace vdbpaint {

namespace {
bool isWord(const std::string& s)
{
    return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isgraph(c) && c != '#'; });
}
} // namespace

ClassTable::ClassTable() { mClasses.push_back({0, "background", defaultClassColor(0)}); }

const ClassInfo* ClassTable::find(int id) const
{
    auto it = std::lower_bound(mClasses.begin(), mClasses.end(), id, [](const ClassInfo& c, int v) { return c.id < v; });
    return it != mClasses.end() && it->id == id ? &*it : nullptr;
}

std::array<uint8_t, 3> ClassTable::colorOf(int id) const
{
    const ClassInfo* info = find(id);
    return info ? info->color : defaultClassColor(id);
}

const ClassInfo* ClassTable::find(std::string_view name) const
{
    auto it = std::find_if(mClasses.begin(), mClasses.end(), [&](const ClassInfo& c) { return c.name == name; });
    return it != mClasses.end() ? &*it : nullptr;
}

void ClassTable::insert(ClassInfo info, const std::string& where)
{
    if (info.id < 0 || info.id > kMaxId)
        throw InputError(fmt::format("{}: class id {} is out of range 0..{}", where, info.id, kMaxId));
    if (!isWord(info.name)) throw InputError(fmt::format("{}: class name '{}' must be one word", where, info.name));
    if (const ClassInfo* other = find(info.name); other && other->id != info.id)
        throw InputError(fmt::format("{}: class name '{}' is already used by id {}", where, info.name, other->id));
    auto it = std::lower_bound(mClasses.begin(), mClasses.end(), info.id, [](const ClassInfo& c, int v) { return c.id < v; });
    if (it != mClasses.end() && it->id == info.id) *it = std::move(info);
    else mClasses.insert(it, std::move(info));
}

ClassTable ClassTable::parse(std::istream& in, const std::string& source)
{
    skipByteOrderMark(in);
    ClassTable table;
    std::vector<bool> seen(kMaxId + 1, false);
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
        std::istringstream fields(line);
        std::vector<std::string> f;
        for (std::string s; fields >> s;) f.push_back(s);
        if (f.empty()) continue;
        const std::string where = fmt::format("{}:{}", source, number);
        if (f.size() != 2 && f.size() != 5)
            throw InputError(fmt::format("{}: expected 'id name [r g b]', got {} fields", where, f.size()));
        const auto integer = [&](const std::string& s, const char* what, int lo, int hi) {
            size_t used = 0;
            int v = 0;
            try {
                v = std::stoi(s, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != s.size() || v < lo || v > hi)
                throw InputError(fmt::format("{}: {} '{}' is not an integer in {}..{}", where, what, s, lo, hi));
            return v;
        };
        ClassInfo info;
        info.id = integer(f[0], "class id", 0, kMaxId);
        info.name = f[1];
        info.color = defaultClassColor(info.id);
        if (f.size() == 5)
            for (int c = 0; c < 3; ++c) info.color[c] = static_cast<uint8_t>(integer(f[2 + c], "colour", 0, 255));
        if (seen[info.id]) throw InputError(fmt::format("{}: class id {} is defined twice", where, info.id));
        seen[info.id] = true;
        table.insert(std::move(info), where);
    }
    return table;
}

ClassTable ClassTable::read(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open class table", file.string()));
    return parse(in, file.string());
}

std::vector<std::string> mergeMissingClasses(ClassTable& table, const ClassTable& other, const std::string& otherName)
{
    std::vector<std::string> conflicts;
    for (const ClassInfo& c : other.classes()) {
        const ClassInfo* same = table.find(c.id);
        const ClassInfo* named = table.find(std::string_view(c.name));
        if (same && same->name != c.name)
            conflicts.push_back(fmt::format("id {} is '{}' here, '{}' in {}", c.id, same->name, c.name, otherName));
        else if (!same && named)
            conflicts.push_back(fmt::format("'{}' is id {} here, {} in {}", c.name, named->id, c.id, otherName));
        else if (!same)
            table.insert(c, otherName);
    }
    return conflicts;
}

std::string ClassTable::toText() const
{
    std::string text;
    for (const ClassInfo& c : mClasses)
        text += fmt::format("{} {} {} {} {}\n", c.id, c.name, c.color[0], c.color[1], c.color[2]);
    return text;
}

int ClassTable::add(const std::string& name)
{
    int id = 1;
    while (id <= kMaxId && find(id)) ++id;
    if (id > kMaxId) throw InputError(fmt::format("no class id left for '{}'", name));
    insert({id, name, defaultClassColor(id)}, fmt::format("new class '{}'", name));
    return id;
}

} // namespace vdbpaint
