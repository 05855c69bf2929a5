// One HDF5 shard of the index: the records of up to about 1,000 styles as columnar datasets
// (chunked, shuffled, deflated), a magic and a named format version as attributes. Layout in
// formats/README.md, "Index shards". Shards are written to a temporary name and renamed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "indexer/style_record.h"

namespace hair {

inline constexpr char kIndexShardMagic[] = "hair-toolkit index shard";
/// Named format versions: readers branch on these.
enum IndexShardVersion : std::uint32_t { kIndexShardVersion1 = 1 };

struct IndexShard {
  std::uint32_t version = kIndexShardVersion1;
  /// JSON text: the build parameters the records were computed with.
  std::string build_parameters;
  /// Identifies the inputs (parameters and source content hashes): a rebuild that would produce
  /// the same shard keeps it (resume).
  std::string inputs_signature;
  /// JSON text: source files of this slice that were left out, with the reason.
  std::string skipped;
  std::vector<StyleRecord> records;
};

/// Writes atomically. Deterministic: the same shard gives the same bytes. Throws IoError.
void WriteIndexShard(const std::filesystem::path& path, const IndexShard& shard);

/// Reads and validates every dataset (sizes, offsets, index ranges, finite values). Throws
/// IoError, or FormatError naming the file and the dataset.
IndexShard ReadIndexShard(const std::filesystem::path& path);

/// Reads only the attributes (version, parameters, signature, skipped), not the datasets.
IndexShard ReadIndexShardHeader(const std::filesystem::path& path);

}  // namespace hair
