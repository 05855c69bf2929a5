// What the index holds for one style H_i (the paper, section D): the rough mesh M_i and the
// metadata the retrieval engine prunes with (x- and y-range, surface area), plus the strand
// samples with tangents that the strand distance (Eq. 1) searches. Computed by the indexer
// (indexer/style_record_builder.h), stored in the shards (index/index_shard.h).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "formats/mesh.h"
#include "formats/oriented_points.h"

namespace hair {

/// StyleRecord::flags bits.
enum StyleFlags : std::uint8_t {
  /// Fewer strands than StyleRecordOptions::sparse_strand_count, such as the USC guide database's
  /// 5 strands per style: the rough mesh is a set of tubes around the strands, not the hair's
  /// outer surface, so its area and extent do not describe the hair volume and retrieval should not
  /// prune on them.
  kStyleSparse = 1,
};

struct StyleRecord {
  std::uint64_t style_id = 0;        // Stable identifier (the database's numbering).
  std::string source_path;           // Relative to the database folder.
  std::uint64_t content_hash = 0;    // Checksum64 of the source file's bytes.
  std::array<float, 6> mesh_bounds{};    // Rough mesh min xyz, max xyz, metres (strands' when the mesh is empty).
  std::array<float, 6> strand_bounds{};  // Strands' min xyz, max xyz, metres.
  float mesh_area = 0;               // Surface area of M_i, square metres.
  float mesh_voxel_size = 0;         // Voxel size M_i was built with, metres.
  std::uint32_t strand_count = 0;    // Strands of two or more vertices.
  std::uint8_t flags = 0;            // StyleFlags.
  float total_length = 0;            // Sum of strand lengths, metres.
  TriangleMesh rough_mesh;           // M_i (positions and faces only).
  OrientedPoints samples;            // Arc-length samples with unit tangents (see max_samples).
  /// At most `coarse_samples` of the samples, spread over the style (one per occupied cell and
  /// tangent direction class): what retrieval's fast stage holds in memory for every style.
  OrientedPoints coarse_samples;
};

/// At most `max_points` of `samples`, one per occupied (cell, tangent class) pair, where the
/// class is the tangent's dominant axis and sign (6 classes) and the cells are the smallest (5 mm,
/// else predicted from the count at 5 mm, then in steps of 2^(1/4)) that fit; the first sample of
/// each pair is kept (deterministic).
OrientedPoints CoarseSamples(const OrientedPoints& samples, int max_points);

}  // namespace hair
