#pragma once
/// @file ForestFile.h
/// @brief Saving and loading a StreamingForest, training state included.
///
/// Format (version 4; all numbers little-endian, as the machines this runs on; older files are
/// read with what they lack empty: version 3 without the class table, version 2 without the
/// feature layout either):
/// - magic "VDBPFRST" (8 bytes), u32 version
/// - schema: i32 dimension, i32 pairable
/// - params: i32 trees, maxDepth, reservoirSize, candidateSplits, thresholdsPerFeature,
///   minSamplesToSplit; f64 minGain; i32 maxSplitsPerUpdate, maxEvaluationsPerUpdate;
///   f64 reevaluateFraction, leafPrior; u64 seed
/// - i32 classCount, u64 samplesSeen, u64 updates, u32 n + n f32 class prior (version 2)
/// - u32 n + n bytes: the feature layout text (StreamingForest::featureLayout), i32 schema.grouped
///   (version 3)
/// - u32 n + n bytes: the class table text (StreamingForest::classTableText) (version 4)
/// - sample store: u64 rows, then rows x dimension f32, then rows u8 labels (only the samples some
///   reservoir refers to, renumbered in order)
/// - per tree: u32 length + the std::mt19937_64 state as text (so training continues exactly as it
///   would have), u32 nodes, each (u8 kind, i32 a, i32 b, f32 threshold, i32 child), u32 leaves,
///   each (u64 seen, u32 size, u32 changed, i32 node, i32 depth, u32 ids[size])
/// - u64 FNV-1a 64 of every byte before it.
///
/// Leaf distributions are not stored separately: they are a function of the reservoirs (class
/// counts of T_n, m_n) and are recomputed on load, bit for bit the same, so a loaded forest
/// predicts exactly like the saved one and, continued with the same batches, trains to the same
/// result. Saving and loading stream the file in 1 MiB pieces, with no copy of it in memory (the
/// file is the stored samples x (4 dimension + 1) bytes + 4 bytes per reservoir entry).

#include "vdbpaint/learn/StreamingForest.h"

#include <filesystem>

namespace vdbpaint {

/// Writes @a forest to @a file through a temporary file renamed over it (AtomicFile.h), so an
/// interrupted save leaves the previous file intact. @throw InputError naming the file.
void saveForest(const StreamingForest& forest, const std::filesystem::path& file);

/// Reads a forest saved by saveForest(). @throw InputError naming @a file and the problem for a
/// missing or unreadable file, a file that is not a forest (magic), an unsupported version, a
/// checksum mismatch (damaged or truncated) or inconsistent contents.
StreamingForest loadForest(const std::filesystem::path& file);

} // namespace vdbpaint
