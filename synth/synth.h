// `hairindex synth`: a procedural hairstyle database. Writes, into one folder,
//   head/head.obj, head/roots.obj, head/head.json   the procedural head all styles grow on
//   styles/style-NNNNNN.hair                         one file per style (Cem Yuksel .hair)
//   manifest.json                                    per style: id, parameters, file, checksum
//   synth.json                                       generator version, seed, strands, vertices
// Styles are generated in parallel (TBB) in batches, so memory stays bounded for any count; a
// rerun keeps every existing style file that is valid for the same options (resume).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "base/progress.h"

namespace hair {

struct SynthOptions {
  /// Number of styles.
  int count = 64;
  /// Strands per style: one per scalp root.
  int strands = 10'000;
  /// Vertices per strand.
  int vertices = 100;
  /// Seed of the database: style i's parameters depend only on (seed, i).
  std::uint64_t seed = 1;
  /// Output folder (created if missing).
  std::filesystem::path output;
  /// Worker threads; 0 uses every core.
  int jobs = 0;

  void Check() const;
};

struct SynthReport {
  int generated = 0;   // Styles grown in this run.
  int kept = 0;        // Valid style files from an earlier run, kept.
  double seconds = 0;  // Wall time.
  bool interrupted = false;
  std::uint64_t bytes = 0;  // Total size of the style files.
};

/// Generates the database. Throws IoError / ValueError. `progress` is called after each style.
SynthReport SynthesizeDatabase(const SynthOptions& options, const ProgressCallback& progress = {});

}  // namespace hair
