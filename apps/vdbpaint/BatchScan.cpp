// One scan of `vdbpaint batch`: import, fuse or load its input, predict, export, with the
// commands' own steps (Steps.h), then its done-record.
#include "Batch.h"
#include "Steps.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/OutputPath.h"
#include "vdbpaint/core/Stopwatch.h"
#include "vdbpaint/eval/LabelEvaluation.h"
#include "vdbpaint/scene/VolumeCheck.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <map>

namespace vdbpaint::cli {

namespace fs = std::filesystem;

namespace {

/// The scene of @a row: its PLY imported, its sequence fused (with the ground-truth label images
/// when the folder has the classes.txt `vdbpaint sample` writes beside them) or its volume loaded.
Scene sceneOf(const ManifestRow& row, const StepProgress& progress)
{
    switch (row.kind) {
    case ScanKind::PlyScan: {
        ImportArgs args;
        args.scan = row.input.string();
        args.classes = row.classes.string();
        if (row.voxel > 0) args.voxel = row.voxel;
        progress("importing", 0, 1, "");
        return importInput(args).scene;
    }
    case ScanKind::Sequence: {
        FuseArgs args;
        args.seq.dir = row.input.string();
        if (row.voxel > 0) args.voxel = row.voxel;
        args.labels = fs::exists(row.input / "classes.txt");
        Scene scene = std::move(fuseInput(args, progress).scene);
        if (!row.classes.empty()) scene.classes = ClassTable::read(row.classes);
        return scene;
    }
    case ScanKind::Volume:
        break;
    }
    progress("loading", 0, 1, "");
    Scene scene = Scene::load(row.input);
    if (!row.classes.empty()) scene.classes = ClassTable::read(row.classes);
    return scene;
}

/// "name=voxels,..." of the label grid, by class id.
std::string labelHistogram(const Scene& scene)
{
    std::map<int32_t, uint64_t> counts;
    for (auto it = scene.label->cbeginValueOn(); it; ++it) ++counts[*it];
    std::string text;
    for (const auto& [id, voxels] : counts) {
        const ClassInfo* info = scene.classes.find(id);
        text += fmt::format("{}{}={}", text.empty() ? "" : ",", info ? info->name : std::to_string(id), voxels);
    }
    return text;
}

/// Writes the outputs --export names into @a dir; returns their names and sizes.
std::vector<std::pair<std::string, uint64_t>> writeOutputs(const BatchRun& run, const Scene& scene, const fs::path& dir,
                                                           const std::string& id)
{
    std::vector<std::string> names;
    if (run.exports("labels")) {
        scene.save(dir / "labels.vdb");
        names.push_back("labels.vdb");
    }
    ExportArgs exportArgs;
    exportArgs.input = id;
    if (run.exports("vdb")) {
        exportArgs.vdb = (dir / "dcc.vdb").string();
        names.push_back("dcc.vdb");
    }
    if (run.exports("mesh")) {
        exportArgs.mesh = (dir / "mesh.ply").string();
        names.push_back("mesh.ply");
    }
    if (!exportArgs.vdb.empty() || !exportArgs.mesh.empty()) exportScene(scene, exportArgs);
    std::vector<std::pair<std::string, uint64_t>> outputs;
    for (const std::string& name : names) outputs.emplace_back(name, fs::file_size(dir / name));
    return outputs;
}

/// Runs the steps of @a row into @a dir; returns its record (@a key its key).
ScanRecord runScan(const BatchRun& run, const ManifestRow& row, const fs::path& dir, const std::string& key,
                   const StepProgress& progress)
{
    const auto start = std::chrono::steady_clock::now();
    prepareOutputFolder(dir);
    fs::remove(dir / kDoneRecordName); // outputs about to change: not done until the new record
    Scene scene = sceneOf(row, progress);
    PredictArgs predict;
    predict.input = row.input.string();
    predict.model = run.args.model;
    predict.iterations = run.args.iterations;
    predictScene(scene, run.model(), predict, progress);
    progress("writing", 0, 1, "");
    ScanRecord record;
    record.key = key;
    record.outputs = writeOutputs(run, scene, dir, row.id);
    record.bandVoxels = scene.activeVoxelCount();
    record.histogram = labelHistogram(scene);
    record.labelChecksum = volumeChecksum(openvdb::GridPtrVec{scene.label});
    if (scene.gtLabel) {
        const LabelScores scores = evaluateLabels(*scene.label, *scene.gtLabel);
        if (scores.evaluated > 0) record.accuracy = scores.overallAccuracy;
    }
    // Whole milliseconds, as the record keeps them: a rerun's summary then rounds them as this one does.
    const double seconds = secondsSince(start);
    record.seconds = std::round(seconds * 1000.0) / 1000.0;
    return record;
}

} // namespace

ScanState runRow(const BatchRun& run, size_t index, const StepProgress& progress, bool& skipped)
{
    const ManifestRow& row = run.manifest.rows[index];
    const fs::path dir = run.rowDir(index);
    const std::string key = run.key(index);
    ScanState state = scanState(row, dir, key);
    skipped = state.status == ScanStatus::Done;
    if (skipped || !row.error.empty()) return state;
    const StepProgress report = progress ? progress : [](const std::string&, size_t, size_t, const std::string&) {};
    std::string error;
    for (int attempt = 0; attempt <= run.args.retry; ++attempt) {
        try {
            state.record = runScan(run, row, dir, key, report);
            writeDoneRecord(dir, *state.record);
            state.status = ScanStatus::Done;
            state.error.clear();
            return state;
        } catch (const std::exception& e) {
            error = e.what();
            if (attempt < run.args.retry) spdlog::warn("{}: {}; retrying ({} of {})", row.id, error, attempt + 1, run.args.retry);
        }
    }
    state.status = ScanStatus::Failed;
    state.record.reset();
    state.error = error;
    try {
        writeFailedRecord(dir, error);
    } catch (const std::exception& e) {
        spdlog::warn("{}: {}", row.id, e.what()); // e.g. the folder could not be made: the summary still says why
    }
    return state;
}

} // namespace vdbpaint::cli
