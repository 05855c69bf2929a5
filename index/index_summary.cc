#include "index/index_summary.h"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "index/index_shard.h"
#include "index/oriented_point_kdtree.h"
#include "index/stored_kdtree.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

json ParseIndexFile(const fs::path& path) {
  const auto bytes = ReadFileBytes(path);
  json root;
  try {
    root = json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    throw FormatError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object() || root.value("format", "") != "hair-toolkit index") throw FormatError(path.string() + ": not a hair-toolkit index.json");
  if (root.value("version", 0u) != kIndexFormatVersion) throw FormatError(path.string() + ": index version is not 1");
  if (!root.contains("shards") || !root["shards"].is_array()) throw FormatError(path.string() + ": expected a \"shards\" array");
  for (std::size_t i = 0; i < root["shards"].size(); ++i) {
    const json& row = root["shards"][i];
    if (!row.is_object() || !row.contains("file") || !row["file"].is_string() || !row.contains("checksum") || !row["checksum"].is_string() ||
        !row.contains("styles") || !row["styles"].is_number_unsigned()) {
      throw FormatError(path.string() + ": shards[" + std::to_string(i) + "]: expected \"file\", \"checksum\" and \"styles\"");
    }
    const std::string file = row["file"].get<std::string>();
    if (file.find('/') != std::string::npos || file.find("..") != std::string::npos) {
      throw FormatError(path.string() + ": shards[" + std::to_string(i) + "]: shard file names must not leave the index folder");
    }
  }
  return root;
}


namespace {

json ParseIndexJson(const fs::path& index) { return ParseIndexFile(index / "index.json"); }

}  // namespace

IndexSummary ReadIndexSummary(const fs::path& index) {
  const json root = ParseIndexJson(index);
  IndexSummary summary;
  summary.format_version = root.value("version", 0u);
  summary.shard_format_version = root.value("shard_format_version", 0u);
  summary.styles = root.value("styles", std::size_t(0));
  summary.shards = root["shards"].size();
  summary.skipped = root.contains("skipped") && root["skipped"].is_array() ? root["skipped"].size() : 0;
  for (const json& row : root["shards"]) {
    summary.shard_files.push_back(row["file"].get<std::string>());
    summary.bytes += row.value("bytes", std::uint64_t(0));
    summary.sparse += row.value("sparse", std::size_t(0));
  }
  summary.build_parameters = root.contains("build_parameters") ? root["build_parameters"].dump() : "{}";
  summary.database = root.contains("database") && root["database"].is_string() ? root["database"].get<std::string>() : "";
  return summary;
}

std::vector<std::string> VerifyIndex(const fs::path& index) {
  const json root = ParseIndexJson(index);
  std::vector<std::string> problems;
  std::size_t styles = 0;
  for (const json& row : root["shards"]) {
    const fs::path path = index / row["file"].get<std::string>();
    try {
      const auto bytes = ReadFileBytes(path);
      const std::string checksum = ChecksumHex(Checksum64(bytes));
      if (checksum != row["checksum"].get<std::string>()) {
        problems.push_back(path.string() + ": checksum " + checksum + " differs from index.json's " + row["checksum"].get<std::string>());
        continue;
      }
      const IndexShard shard = ReadIndexShard(path);
      // Every style's samples are in stored k-d tree order, and the stored tree finds what FLANN's
      // tree over the same samples finds: each sample itself, at distance zero.
      std::vector<std::string> tree_problems(shard.records.size());
      tbb::parallel_for(std::size_t(0), shard.records.size(), [&](std::size_t i) {
        const StyleRecord& record = shard.records[i];
        const std::string where = path.string() + ": style " + std::to_string(record.style_id) + ": ";
        const StoredKdTree stored(record.samples);
        if (const std::string order = stored.CheckOrder(); !order.empty()) {
          tree_problems[i] = where + "the samples are not in stored k-d tree order (" + order + ")";
          return;
        }
        const OrientedPointKdTree reference(record.samples);
        const std::size_t n = record.samples.size();
        for (std::size_t j = 0; j < n; j += std::max<std::size_t>(1, n / 16)) {
          const float* p = &record.samples.positions[3 * j];
          const float* t = &record.samples.tangents[3 * j];
          const auto a = stored.NearestCompatible(p, t), b = reference.NearestCompatible(p, t);
          if (stored.Nearest(p).squared_distance != 0 || a.squared_distance != 0 || a.index != b.index) {
            tree_problems[i] = where + "its k-d tree does not find sample " + std::to_string(j);
            return;
          }
        }
      });
      for (const std::string& problem : tree_problems) {
        if (!problem.empty()) problems.push_back(problem);
      }
      if (shard.records.size() != row["styles"].get<std::size_t>()) {
        problems.push_back(path.string() + ": holds " + std::to_string(shard.records.size()) + " styles; index.json says " + std::to_string(row["styles"].get<std::size_t>()));
      }
      styles += shard.records.size();
    } catch (const std::exception& e) {
      problems.push_back(e.what());
    }
  }
  if (problems.empty() && styles != root.value("styles", std::size_t(0))) {
    problems.push_back((index / "index.json").string() + ": lists " + std::to_string(root.value("styles", 0)) + " styles but the shards hold " + std::to_string(styles));
  }
  return problems;
}

}  // namespace hair
