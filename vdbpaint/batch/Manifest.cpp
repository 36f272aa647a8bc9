#include "vdbpaint/batch/Manifest.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/TextInput.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace vdbpaint {

namespace fs = std::filesystem;

namespace {

constexpr const char* kColumns[] = {"id", "input", "output", "classes", "voxel"};

std::vector<std::string> splitTabs(const std::string& line)
{
    std::vector<std::string> cells;
    std::istringstream in(line);
    for (std::string cell; std::getline(in, cell, '\t');) {
        const auto first = cell.find_first_not_of(" \r");
        const auto last = cell.find_last_not_of(" \r");
        cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
    }
    return cells;
}

bool isBlankOrComment(const std::string& line)
{
    const auto first = line.find_first_not_of(" \t\r");
    return first == std::string::npos || line[first] == '#';
}

/// The column index of each header name. @throw InputError for an unknown or repeated column.
std::map<std::string, size_t> parseHeader(const std::vector<std::string>& cells, const std::string& where)
{
    std::map<std::string, size_t> columns;
    for (size_t i = 0; i < cells.size(); ++i) {
        if (std::find(std::begin(kColumns), std::end(kColumns), cells[i]) == std::end(kColumns))
            throw InputError(fmt::format("{}: unknown column '{}' (the columns are id, input, output, classes, voxel)", where, cells[i]));
        if (!columns.emplace(cells[i], i).second) throw InputError(fmt::format("{}: column '{}' given twice", where, cells[i]));
    }
    if (!columns.count("id") || !columns.count("input"))
        throw InputError(fmt::format("{}: the header must name the columns id and input (tab-separated)", where));
    return columns;
}

bool validId(const std::string& id)
{
    return !id.empty() && id != "." && id != ".." &&
           std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isalnum(c) || c == '.' || c == '_' || c == '-'; });
}

/// The kind of @a input by what it is. @throw InputError when it is missing or of no kind batch reads.
ScanKind scanKind(const fs::path& input)
{
    std::error_code ec;
    if (fs::is_directory(input, ec)) return ScanKind::Sequence;
    if (!fs::exists(input, ec)) throw InputError(fmt::format("{}: no such file or folder", input.string()));
    std::string ext = input.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".ply") return ScanKind::PlyScan;
    if (ext == ".vdb") return ScanKind::Volume;
    throw InputError(fmt::format("{}: not a PLY scan (.ply), a vdbpaint volume (.vdb) or a sequence folder", input.string()));
}

double parseVoxel(const std::string& text)
{
    size_t used = 0;
    double voxel = 0.0;
    try {
        voxel = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(voxel) || voxel < 1e-4 || voxel > 1.0)
        throw InputError(fmt::format("voxel '{}' is not a size in metres in 0.0001..1", text));
    return voxel;
}

/// The row of @a cells; throws InputError (without the file and line) for a bad one.
void fillRow(ManifestRow& row, const std::vector<std::string>& cells, const std::map<std::string, size_t>& columns,
             const fs::path& folder)
{
    const auto cell = [&](const char* name) -> std::string {
        const auto it = columns.find(name);
        if (it == columns.end() || it->second >= cells.size() || cells[it->second] == "-") return "";
        return cells[it->second];
    };
    row.id = cell("id");
    if (!validId(row.id)) throw InputError(fmt::format("id '{}' must be letters, digits, '.', '_' or '-'", row.id));
    const std::string input = cell("input");
    if (input.empty()) throw InputError(fmt::format("{}: no input", row.id));
    row.input = (folder / input).lexically_normal();
    row.kind = scanKind(row.input);
    row.output = cell("output").empty() ? row.id : cell("output");
    const fs::path output(row.output);
    if (output.is_absolute() || output.lexically_normal().string().rfind("..", 0) == 0)
        throw InputError(fmt::format("output '{}' must be a folder inside the output folder", row.output));
    if (!cell("classes").empty()) {
        row.classes = (folder / cell("classes")).lexically_normal();
        if (!fs::is_regular_file(row.classes)) throw InputError(fmt::format("{}: no such class table", row.classes.string()));
    }
    if (!cell("voxel").empty()) {
        if (row.kind == ScanKind::Volume)
            throw InputError(fmt::format("{}: a volume keeps its own voxel size; leave voxel empty", row.input.string()));
        row.voxel = parseVoxel(cell("voxel"));
    }
}

/// Marks later rows that repeat an id or an output folder of an earlier good row.
void markDuplicates(Manifest& manifest)
{
    std::map<std::string, size_t> ids, outputs;
    for (ManifestRow& row : manifest.rows) {
        if (!row.error.empty()) continue;
        const std::string where = fmt::format("{}:{}", manifest.file.string(), row.line);
        if (const auto it = ids.find(row.id); it != ids.end())
            row.error = fmt::format("{}: duplicate id '{}' (first on line {})", where, row.id, it->second);
        else if (const auto out = outputs.find(fs::path(row.output).lexically_normal().string()); out != outputs.end())
            row.error = fmt::format("{}: output folder '{}' is also line {}'s", where, row.output, out->second);
        if (!row.error.empty()) continue;
        ids.emplace(row.id, row.line);
        outputs.emplace(fs::path(row.output).lexically_normal().string(), row.line);
    }
}

} // namespace

std::vector<std::string> Manifest::errors() const
{
    std::vector<std::string> out;
    for (const ManifestRow& row : rows)
        if (!row.error.empty()) out.push_back(row.error);
    return out;
}

Manifest readManifest(const fs::path& file)
{
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot be read", file.string()));
    skipByteOrderMark(in);
    Manifest manifest{file, {}};
    const fs::path folder = fs::absolute(file).parent_path();
    std::map<std::string, size_t> columns;
    size_t lineNumber = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNumber;
        if (isBlankOrComment(line)) continue;
        const std::string where = fmt::format("{}:{}", file.string(), lineNumber);
        if (columns.empty()) {
            columns = parseHeader(splitTabs(line), where);
            continue;
        }
        ManifestRow row;
        row.line = lineNumber;
        try {
            fillRow(row, splitTabs(line), columns, folder);
        } catch (const InputError& e) {
            row.error = fmt::format("{}: {}", where, e.what());
        }
        manifest.rows.push_back(std::move(row));
    }
    if (columns.empty()) throw InputError(fmt::format("{}: no header line (id, input, ... tab-separated)", file.string()));
    if (manifest.rows.empty()) throw InputError(fmt::format("{}: no scans listed", file.string()));
    markDuplicates(manifest);
    return manifest;
}

} // namespace vdbpaint
