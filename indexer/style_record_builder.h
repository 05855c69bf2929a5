// The indexer's computation of one style's record (index/style_record.h): the rough mesh M_i, its
// metadata and the strand samples with tangents (the paper, section D).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "formats/oriented_points.h"
#include "index/style_record.h"
#include "indexer/rough_mesh.h"

namespace hair {

struct StyleRecordOptions {
  RoughMeshOptions rough_mesh;
  /// Arc-length spacing of the strand samples, metres.
  double sample_spacing = 0.005;
  /// Most samples kept per style: a style with more keeps every k-th strand (the smallest k that
  /// fits). 32,768 samples at 5 mm are about 1,000 shoulder-length strands, denser than the
  /// ~100 strands a video query has; 0 keeps every sample.
  int max_samples = 32768;
  /// Most coarse samples per style (StyleRecord::coarse_samples); 0 stores none. Retrieval holds
  /// them in memory, 9 bytes each (645 MB for 35,000 styles). Measured at 35,000 styles
  /// (benchmarks/RESULTS.md, "Retrieval"): with 512 the exhaustive top 20 ranked up to 2,400th in
  /// the fast stage, with 2,048 within the first few hundred.
  int coarse_samples = 2048;
  /// Styles with fewer strands are flagged kStyleSparse.
  int sparse_strand_count = 100;

  void Check() const;
};

/// Computes the record of one style. `source_path` and `content_hash` are filled by the caller.
StyleRecord ComputeStyleRecord(const HairModel& model, const StyleRecordOptions& options, RoughMeshReport* rough_mesh_report = nullptr);

}  // namespace hair
