// One HDF5 shard of the index: the records of up to about 1,000 styles as columnar datasets
// (chunked; shuffled and deflated but for the samples), a magic and a named format version as attributes. Layout in
// formats/README.md, "Index shards". Shards are written to a temporary name and renamed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "index/style_record.h"

namespace hair {

inline constexpr char kIndexShardMagic[] = "hair-toolkit index shard";
/// Named format versions: readers branch on these.
enum IndexShardVersion : std::uint32_t {
  kIndexShardVersion1 = 1,  // float32 vertices and samples (no longer read: rebuild the index).
  kIndexShardVersion2 = 2,  // uint16 vertices and sample positions in each style's box, int8 tangents.
  kIndexShardVersion3 = 3,  // Version 2 and the coarse samples.
  kIndexShardVersion4 = 4,  // Samples in stored k-d tree order (indexer/stored_kdtree.h), not deflated.
  kIndexShardVersionCurrent = kIndexShardVersion4,
};

struct IndexShard {
  std::uint32_t version = kIndexShardVersionCurrent;
  /// JSON text: the build parameters the records were computed with.
  std::string build_parameters;
  /// Identifies the inputs (parameters and source content hashes): a rebuild that would produce
  /// the same shard keeps it (resume).
  std::string inputs_signature;
  /// JSON text: source files of this slice that were left out, with the reason.
  std::string skipped;
  /// Styles flagged kStyleSparse (an attribute, so that a header read gives it): set by the writer.
  std::uint64_t sparse_styles = 0;
  std::vector<StyleRecord> records;
};

/// Styles of `records` flagged kStyleSparse.
std::uint64_t CountSparseStyles(const std::vector<StyleRecord>& records);

/// Writes atomically. Deterministic: the same shard gives the same bytes. Throws IoError.
/// Vertices and sample positions are stored as uint16 within the style's mesh_bounds and
/// strand_bounds (steps of extent / 65535, about 10 micrometres), tangents as int8 (round(127 t)):
/// what is read back differs from what was written by at most half a step and half a degree.
void WriteIndexShard(const std::filesystem::path& path, const IndexShard& shard);

/// Reads and validates every dataset (sizes, offsets, index ranges, finite values). Throws
/// IoError, or FormatError naming the file and the dataset.
IndexShard ReadIndexShard(const std::filesystem::path& path);

/// Reads only the attributes (version, parameters, signature, skipped), not the datasets.
IndexShard ReadIndexShardHeader(const std::filesystem::path& path);

/// A shard opened for retrieval: every style's metadata is read (and checked) at open; rough
/// meshes and samples, the bulk of the bytes, are read per style on request, so that memory stays
/// bounded however large the index. Thread-safe.
class IndexShardReader {
 public:
  /// Throws IoError, or FormatError naming the file and the dataset.
  explicit IndexShardReader(const std::filesystem::path& path);
  ~IndexShardReader();
  IndexShardReader(IndexShardReader&&) noexcept;
  IndexShardReader& operator=(IndexShardReader&&) noexcept;

  /// The attributes and the records, without rough meshes, samples and coarse samples.
  const IndexShard& metadata() const;
  /// Style `style`'s coarse samples, decoded from memory (they are read at open: 9 bytes a point).
  OrientedPoints CoarseSamples(std::size_t style) const;
  std::size_t size() const { return metadata().records.size(); }
  std::size_t sample_count(std::size_t style) const;
  std::size_t coarse_count(std::size_t style) const;
  /// Style `style` of this shard (0-based), samples in stored k-d tree order. Throw FormatError on
  /// damaged data.
  OrientedPoints ReadSamples(std::size_t style) const;
  TriangleMesh ReadRoughMesh(std::size_t style) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair
