#include "index/hair_index.h"

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "index/index_summary.h"

namespace hair {

HairIndex::HairIndex(const std::filesystem::path& index) : path_(index) {
  const IndexSummary summary = ReadIndexSummary(index);
  build_parameters_ = summary.build_parameters;
  database_ = summary.database;
  const nlohmann::json parameters = nlohmann::json::parse(build_parameters_, nullptr, false);
  if (parameters.is_object() && parameters.contains("sample_spacing") && parameters["sample_spacing"].is_number()) sample_spacing_ = parameters["sample_spacing"].get<double>();
  for (const std::string& file : summary.shard_files) {
    shards_.emplace_back(index / file);
    const std::size_t shard = shards_.size() - 1;
    for (std::size_t row = 0; row < shards_.back().size(); ++row) where_.emplace_back(std::uint32_t(shard), std::uint32_t(row));
  }
  if (where_.size() != summary.styles) {
    throw FormatError((index / "index.json").string() + ": lists " + std::to_string(summary.styles) + " styles but the shards hold " + std::to_string(where_.size()));
  }
}

}  // namespace hair
