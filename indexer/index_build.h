// `hairindex build`, `info` and `verify`: a database folder of strand files becomes an index
// folder of HDF5 shards (index_shard.h) and an index.json that lists them with their checksums.
//
// Resumable: shard k holds styles [k S, (k + 1) S); a shard file whose inputs signature (build
// parameters and every source file's content hash) matches is kept, so a build killed at any
// point and rerun gives the same index as an uninterrupted one. A source file that cannot be read
// is left out with its path and reason (index.json "skipped"); the rest of the build goes on.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"
#include "index/index_summary.h"
#include "indexer/style_record_builder.h"

namespace hair {

struct IndexBuildOptions {
  /// Database folder: a `hairindex synth` database (its manifest.json lists the styles) or any
  /// folder of strand files (every readable strand file below it, sorted by path).
  std::filesystem::path database;
  /// Index folder (created).
  std::filesystem::path output;
  /// Styles per shard. A shard's records are held in memory until it is written (about 1 MB per
  /// style at the default sample limit), so this bounds the build's memory.
  int styles_per_shard = 250;
  /// Worker threads; 0 uses every core.
  int jobs = 0;
  /// Build only slice `slice` (1-based) of `slices`: shards k with k mod slices == slice - 1,
  /// listed in slice-K-of-N.json instead of index.json; `hairindex merge` joins the slices. For
  /// cluster schedulers (a Slurm array job runs one slice per task).
  int slice = 1, slices = 1;
  StyleRecordOptions features;

  void Check() const;
};

struct SkippedStyle {
  std::string path;    // Relative to the database folder.
  std::string reason;  // The reader's error.
};

struct IndexBuildReport {
  std::size_t styles_indexed = 0;
  std::size_t sparse = 0;  // Styles flagged kStyleSparse.
  std::vector<SkippedStyle> skipped;
  int shards_built = 0, shards_kept = 0;
  bool interrupted = false;
  double seconds = 0;
};

IndexBuildReport BuildIndex(const IndexBuildOptions& options, const ProgressCallback& progress = {});

/// Joins the slice-K-of-N.json files of a sliced build in `index` into index.json, after
/// checking that all N slices are there, were built with the same parameters and cover every
/// shard once. Throws FormatError / IoError naming what is missing.
void MergeIndexSlices(const std::filesystem::path& index);

}  // namespace hair
