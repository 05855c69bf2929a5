// index.json, the index folder's table of shards (written by `hairindex build`): its summary,
// read and checked, and a full check of every shard. The read side, beside the shard reader, so
// that retrieval opens an index without the build's dependencies.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hair {

/// index.json's "version".
inline constexpr std::uint32_t kIndexFormatVersion = 1;

/// Parses an index.json (or a slice of a sliced build) at `path` and checks its schema and shard
/// rows. Throws IoError / FormatError naming `path`.
nlohmann::json ParseIndexFile(const std::filesystem::path& path);

struct IndexSummary {
  std::uint32_t format_version = 0;        // index.json's.
  std::uint32_t shard_format_version = 0;  // The shards'.
  std::size_t styles = 0, skipped = 0, shards = 0;
  std::size_t sparse = 0;  // Styles flagged kStyleSparse.
  std::uint64_t bytes = 0;
  std::string build_parameters;  // JSON text.
  std::string database;          // The database folder the index was built from, as given.
  std::vector<std::string> shard_files;  // In order; names inside the index folder.
};

/// Reads index.json (checked: schema, shard rows). Throws IoError / FormatError.
IndexSummary ReadIndexSummary(const std::filesystem::path& index);

/// Checks every shard: its checksum against index.json, its schema and every dataset (sizes,
/// offsets, index ranges, finite values), and that every style's k-d tree builds and finds the
/// style's own samples. Returns one line per problem; empty when all is well.
std::vector<std::string> VerifyIndex(const std::filesystem::path& index);

}  // namespace hair
