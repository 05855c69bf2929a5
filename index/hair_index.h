// An index opened for retrieval: every style's metadata in memory (a few hundred bytes a style, so
// 35,000 styles take a few MB), rough meshes and samples read per style on request (bounded memory
// however large the index).
#pragma once

#include <cstdint>
#include <filesystem>
#include <utility>
#include <vector>

#include "index/index_shard.h"

namespace hair {

class HairIndex {
 public:
  /// Opens `index`/index.json and every shard it lists. Throws IoError / FormatError naming the file.
  explicit HairIndex(const std::filesystem::path& index);

  std::size_t size() const { return where_.size(); }
  /// Style i (0-based, in index order): its metadata, without rough mesh and samples.
  const StyleRecord& style(std::size_t i) const { return shards_[where_[i].first].metadata().records[where_[i].second]; }
  std::size_t sample_count(std::size_t i) const { return shards_[where_[i].first].sample_count(where_[i].second); }
  std::size_t coarse_count(std::size_t i) const { return shards_[where_[i].first].coarse_count(where_[i].second); }
  /// Style i's coarse samples, from memory.
  OrientedPoints CoarseSamples(std::size_t i) const { return shards_[where_[i].first].CoarseSamples(where_[i].second); }
  /// Thread-safe; throw FormatError on damaged data.
  OrientedPoints ReadSamples(std::size_t i) const { return shards_[where_[i].first].ReadSamples(where_[i].second); }
  TriangleMesh ReadRoughMesh(std::size_t i) const { return shards_[where_[i].first].ReadRoughMesh(where_[i].second); }
  /// The index's build parameters (JSON text), e.g. the sample spacing queries should match.
  const std::string& build_parameters() const { return build_parameters_; }
  double sample_spacing() const { return sample_spacing_; }
  const std::filesystem::path& path() const { return path_; }
  /// The database folder the index was built from, as recorded in index.json.
  const std::string& database() const { return database_; }

 private:
  std::filesystem::path path_;
  std::string build_parameters_, database_;
  double sample_spacing_ = 0.005;
  std::vector<IndexShardReader> shards_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> where_;  // (shard, row) per style.
};

}  // namespace hair
