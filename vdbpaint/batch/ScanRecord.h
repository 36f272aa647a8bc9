#pragma once
/// @file ScanRecord.h
/// @brief What a batch knows of each scan between runs: the done-record written after a scan's
/// outputs (what they were made from, their sizes, the scan's figures), the failure record, and
/// the summary of a whole manifest built from them.
///
/// A scan is done when its done-record (`done.tsv` in its folder) has the key of the current run
/// (the inputs' sizes and modification times, the model's checksum, the options) and every output
/// it lists has the size it lists. Both records are written atomically after the outputs, so a
/// run killed at any moment leaves each scan done, or not done and redone by the next run.

#include "vdbpaint/batch/Manifest.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vdbpaint {

/// The done-record's file name in a scan's folder.
inline constexpr const char* kDoneRecordName = "done.tsv";
/// The failure record's file name (the last error of the scan).
inline constexpr const char* kFailedRecordName = "failed.txt";

/// The key of @a row's outputs: the size and modification time of its input (for a folder: its
/// file count, total size and newest time) and class table, @a modelChecksum and @a options
/// (the options that change the outputs, as text). One "name value" line each.
std::string scanKey(const ManifestRow& row, uint64_t modelChecksum, const std::string& options);

/// The figures and outputs of a finished scan.
struct ScanRecord {
    std::string key;
    double seconds = 0.0;
    uint64_t bandVoxels = 0;
    std::string histogram;            ///< "name=voxels,..." of the label grid, by class id
    std::optional<double> accuracy;   ///< overall accuracy against gt_label, when the input has it
    std::string labelChecksum;        ///< the label grid's checksum (two runs' grids are the same when equal)
    std::vector<std::pair<std::string, uint64_t>> outputs; ///< file names in the scan's folder, sizes
};

/// Writes @a record as @a dir / kDoneRecordName, atomically, and removes a failure record.
void writeDoneRecord(const std::filesystem::path& dir, const ScanRecord& record);
/// Writes @a error as @a dir / kFailedRecordName, atomically, and removes a done-record.
void writeFailedRecord(const std::filesystem::path& dir, const std::string& error);
/// The done-record in @a dir if there is a readable one (nothing for none or a damaged one).
std::optional<ScanRecord> readDoneRecord(const std::filesystem::path& dir);

enum class ScanStatus { Done, Failed, Pending };
const char* statusName(ScanStatus status);

/// Where a scan stands: done (with its record), failed (with the error) or not run yet.
struct ScanState {
    ScanStatus status = ScanStatus::Pending;
    std::optional<ScanRecord> record;
    std::string error;
};

/// The state of @a row in its folder @a dir for a run whose key for it is @a key: a bad row is
/// failed with its manifest error; a done-record of another key, or with an output missing or of
/// another size, is not done.
ScanState scanState(const ManifestRow& row, const std::filesystem::path& dir, const std::string& key);

/// summary.tsv: a header, then one line per row: id, status, seconds, band_voxels, accuracy,
/// label_checksum, classes (the histogram), error.
std::string summaryText(const Manifest& manifest, const std::vector<ScanState>& states);

} // namespace vdbpaint
