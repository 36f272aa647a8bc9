#include "vdbpaint/batch/ScanRecord.h"
#include "vdbpaint/core/AtomicFile.h"

#include <fmt/format.h>

#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace vdbpaint {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRecordHeader = "vdbpaint batch record 1";

/// Nanoseconds since the Unix epoch (std::filesystem's clock has another epoch in libstdc++).
int64_t modificationTime(const fs::path& file)
{
    struct stat s {};
    if (::stat(file.c_str(), &s) != 0) return 0;
    return int64_t(s.st_mtim.tv_sec) * 1000000000 + s.st_mtim.tv_nsec;
}

/// "files bytes newest-time" of @a path: one file, or every file under a folder.
std::string stamp(const fs::path& path)
{
    std::error_code ec;
    if (!fs::is_directory(path, ec)) {
        if (!fs::exists(path, ec)) return "missing";
        return fmt::format("1 {} {}", fs::file_size(path), modificationTime(path));
    }
    uint64_t files = 0, bytes = 0;
    int64_t newest = 0;
    for (const auto& entry : fs::recursive_directory_iterator(path, ec)) {
        if (!entry.is_regular_file()) continue;
        ++files;
        bytes += entry.file_size();
        newest = std::max(newest, modificationTime(entry.path()));
    }
    return fmt::format("{} {} {}", files, bytes, newest);
}

std::string escapeTabs(std::string text)
{
    for (char& c : text)
        if (c == '\t' || c == '\n' || c == '\r') c = ' ';
    return text;
}

std::string formatRecord(const ScanRecord& r)
{
    std::string text = std::string(kRecordHeader) + "\n";
    std::istringstream key(r.key);
    for (std::string line; std::getline(key, line);) text += "key\t" + line + "\n";
    text += fmt::format("seconds\t{:.3f}\nband_voxels\t{}\nclasses\t{}\n", r.seconds, r.bandVoxels, r.histogram);
    if (r.accuracy) text += fmt::format("accuracy\t{:.4f}\n", *r.accuracy);
    text += fmt::format("label_checksum\t{}\n", r.labelChecksum);
    for (const auto& [name, size] : r.outputs) text += fmt::format("output\t{}\t{}\n", name, size);
    return text;
}

void writeText(const fs::path& file, const std::string& text)
{
    writeFileAtomically(file, [&](std::ostream& out) { out << text; });
}

/// One field of a record line into @a r; false for an unknown field.
bool readField(ScanRecord& r, const std::string& field, std::istringstream& rest)
{
    std::string value;
    std::getline(rest, value);
    if (field == "key") r.key += value + "\n";
    else if (field == "seconds") r.seconds = std::stod(value);
    else if (field == "band_voxels") r.bandVoxels = std::stoull(value);
    else if (field == "classes") r.histogram = value;
    else if (field == "accuracy") r.accuracy = std::stod(value);
    else if (field == "label_checksum") r.labelChecksum = value;
    else if (field == "output") {
        const auto tab = value.rfind('\t');
        if (tab == std::string::npos) return false;
        r.outputs.emplace_back(value.substr(0, tab), std::stoull(value.substr(tab + 1)));
    } else return false;
    return true;
}

bool outputsIntact(const fs::path& dir, const ScanRecord& record)
{
    std::error_code ec;
    for (const auto& [name, size] : record.outputs)
        if (fs::file_size(dir / name, ec) != size || ec) return false;
    return true;
}

} // namespace

std::string scanKey(const ManifestRow& row, uint64_t modelChecksum, const std::string& options)
{
    std::string key = fmt::format("input {} {}\n", row.input.string(), stamp(row.input));
    if (!row.classes.empty()) key += fmt::format("classes {} {}\n", row.classes.string(), stamp(row.classes));
    key += fmt::format("voxel {}\nmodel {:016x}\noptions {}\n", row.voxel, modelChecksum, options);
    return key;
}

void writeDoneRecord(const fs::path& dir, const ScanRecord& record)
{
    writeText(dir / kDoneRecordName, formatRecord(record));
    fs::remove(dir / kFailedRecordName);
}

void writeFailedRecord(const fs::path& dir, const std::string& error)
{
    fs::remove(dir / kDoneRecordName);
    writeText(dir / kFailedRecordName, escapeTabs(error) + "\n");
}

std::optional<ScanRecord> readDoneRecord(const fs::path& dir)
{
    std::ifstream in(dir / kDoneRecordName);
    std::string line;
    if (!in || !std::getline(in, line) || line != kRecordHeader) return std::nullopt;
    ScanRecord record;
    try {
        while (std::getline(in, line)) {
            std::istringstream fields(line);
            std::string field;
            std::getline(fields, field, '\t');
            if (!readField(record, field, fields)) return std::nullopt;
        }
    } catch (const std::exception&) {
        return std::nullopt; // a number that does not parse: a damaged record is no record
    }
    return record;
}

const char* statusName(ScanStatus status)
{
    switch (status) {
    case ScanStatus::Done: return "done";
    case ScanStatus::Failed: return "failed";
    case ScanStatus::Pending: return "pending";
    }
    return "?";
}

ScanState scanState(const ManifestRow& row, const fs::path& dir, const std::string& key)
{
    ScanState state;
    if (!row.error.empty()) {
        state.status = ScanStatus::Failed;
        state.error = row.error;
        return state;
    }
    state.record = readDoneRecord(dir);
    if (state.record && state.record->key == key && outputsIntact(dir, *state.record)) {
        state.status = ScanStatus::Done;
        return state;
    }
    state.record.reset();
    std::ifstream failed(dir / kFailedRecordName);
    if (failed && std::getline(failed, state.error)) state.status = ScanStatus::Failed;
    return state;
}

std::string summaryText(const Manifest& manifest, const std::vector<ScanState>& states)
{
    std::string text = "id\tstatus\tseconds\tband_voxels\taccuracy\tlabel_checksum\tclasses\terror\n";
    for (size_t i = 0; i < manifest.rows.size() && i < states.size(); ++i) {
        const ScanState& s = states[i];
        const std::string id = manifest.rows[i].id.empty() ? fmt::format("line{}", manifest.rows[i].line) : manifest.rows[i].id;
        if (s.record) {
            const ScanRecord& r = *s.record;
            text += fmt::format("{}\t{}\t{:.2f}\t{}\t{}\t{}\t{}\t\n", id, statusName(s.status), r.seconds, r.bandVoxels,
                                r.accuracy ? fmt::format("{:.4f}", *r.accuracy) : "-", r.labelChecksum, r.histogram);
        } else {
            text += fmt::format("{}\t{}\t-\t-\t-\t-\t-\t{}\n", id, statusName(s.status), s.error.empty() ? "-" : escapeTabs(s.error));
        }
    }
    return text;
}

} // namespace vdbpaint
