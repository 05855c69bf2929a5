#include "indexer/index_build.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"
#include "formats/strand_formats.h"
#include "index/index_shard.h"
#include "index/oriented_point_kdtree.h"
#include "index/stored_kdtree.h"

namespace hair {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


struct SourceStyle {
  std::uint64_t style_id;
  std::string path;  // Relative to the database folder.
};

std::vector<SourceStyle> ListStyles(const fs::path& database) {
  std::vector<SourceStyle> styles;
  const fs::path manifest_path = database / "manifest.json";
  std::error_code ec;
  if (fs::exists(manifest_path, ec)) {
    const auto bytes = ReadFileBytes(manifest_path);
    json manifest;
    try {
      manifest = json::parse(bytes.begin(), bytes.end());
    } catch (const json::exception& e) {
      throw FormatError(manifest_path.string() + ": not valid JSON (" + e.what() + ")");
    }
    if (!manifest.contains("styles") || !manifest["styles"].is_array()) throw FormatError(manifest_path.string() + ": expected a \"styles\" array");
    for (std::size_t i = 0; i < manifest["styles"].size(); ++i) {
      const json& row = manifest["styles"][i];
      if (!row.is_object() || !row.contains("file") || !row["file"].is_string() || !row.contains("id") || !row["id"].is_number_unsigned()) {
        throw FormatError(manifest_path.string() + ": styles[" + std::to_string(i) + "]: expected \"id\" (an unsigned integer) and \"file\" (a string)");
      }
      styles.push_back({row["id"].get<std::uint64_t>(), row["file"].get<std::string>()});
    }
    return styles;
  }
  if (!fs::is_directory(database, ec)) throw IoError(database.string() + ": no such database folder");
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(database)) {
    if (!entry.is_regular_file()) continue;
    try {
      StrandFormatFromExtension(entry.path());
    } catch (const ValueError&) {
      continue;  // Not a strand file by name: licences, readmes, meshes of other extensions.
    }
    files.push_back(fs::relative(entry.path(), database).generic_string());
  }
  std::sort(files.begin(), files.end());
  for (std::size_t i = 0; i < files.size(); ++i) styles.push_back({i, files[i]});
  return styles;
}

json BuildParametersJson(const IndexBuildOptions& options) {
  const RoughMeshOptions& m = options.features.rough_mesh;
  return json{{"styles_per_shard", options.styles_per_shard},
              {"sample_spacing", options.features.sample_spacing},
              {"max_samples", options.features.max_samples},
              {"coarse_samples", options.features.coarse_samples},
              {"sparse_strand_count", options.features.sparse_strand_count},
              {"shard_format_version", kIndexShardVersionCurrent},
              {"rough_mesh", {{"voxel_size", m.voxel_size}, {"dilation", m.dilation}, {"closing_steps", m.closing_steps},
                              {"smoothing_iterations", m.smoothing_iterations}, {"remove_inner_layer", m.remove_inner_layer}, {"max_vertices", m.max_vertices},
                              {"centre", m.centre}}}};
}

std::string ShardName(std::size_t k) {
  char name[32];
  std::snprintf(name, sizeof(name), "shard-%05zu.h5", k);
  return name;
}

std::string SliceName(int slice, int slices) { return "slice-" + std::to_string(slice) + "-of-" + std::to_string(slices) + ".json"; }

}  // namespace

void MergeIndexSlices(const fs::path& index) {
  std::vector<json> slices;
  std::error_code ec;
  if (!fs::is_directory(index, ec)) throw IoError(index.string() + ": no such index folder");
  for (const auto& entry : fs::directory_iterator(index)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("slice-") && name.ends_with(".json")) slices.push_back(ParseIndexFile(entry.path()));
  }
  if (slices.empty()) throw FormatError(index.string() + ": no slice-K-of-N.json files to merge");
  const int count = slices.front().value("slices", 0);
  const json parameters = slices.front()["build_parameters"];
  const std::size_t total_shards = slices.front().value("total_shards", std::size_t(0));
  std::vector<int> seen(std::size_t(std::max(count, 1)) + 1, 0);
  std::vector<json> rows(total_shards);
  json skipped = json::array();
  std::size_t styles = 0;
  for (const json& slice : slices) {
    const int k = slice.value("slice", 0);
    if (slice.value("slices", 0) != count || k < 1 || k > count) throw FormatError(index.string() + ": slice files disagree on the number of slices");
    if (slice["build_parameters"] != parameters || slice.value("total_shards", std::size_t(0)) != total_shards) {
      throw FormatError(index.string() + ": slice " + std::to_string(k) + " was built with other parameters");
    }
    ++seen[k];
    for (const json& row : slice["shards"]) {
      const std::string file = row["file"].get<std::string>();
      const std::size_t shard = std::strtoull(file.c_str() + 6, nullptr, 10);  // "shard-NNNNN.h5"
      if (shard >= total_shards || !rows[shard].is_null()) throw FormatError(index.string() + ": shard " + file + " is listed twice or out of range");
      rows[shard] = row;
    }
    styles += slice.value("styles", std::size_t(0));
    for (const json& s : slice["skipped"]) skipped.push_back(s);
  }
  for (int k = 1; k <= count; ++k) {
    if (seen[k] != 1) throw FormatError(index.string() + ": slice " + std::to_string(k) + " of " + std::to_string(count) + " is missing or repeated");
  }
  json shard_rows = json::array();
  for (std::size_t k = 0; k < total_shards; ++k) {
    if (rows[k].is_null()) throw FormatError(index.string() + ": shard " + ShardName(k) + " is in no slice");
    shard_rows.push_back(rows[k]);
  }
  json merged = slices.front();
  merged.erase("slice");
  merged.erase("slices");
  merged.erase("total_shards");
  merged["styles"] = styles;
  merged["shards"] = shard_rows;
  merged["skipped"] = skipped;
  WriteFileAtomically(index / "index.json", merged.dump(1) + "\n");
}

void IndexBuildOptions::Check() const {
  features.Check();
  if (database.empty()) throw ValueError("build: a database folder is required");
  if (output.empty()) throw ValueError("build: an output folder (-o) is required");
  if (styles_per_shard < 1 || styles_per_shard > 100'000) throw ValueError("build: --styles-per-shard must be in [1, 10^5]");
  if (jobs < 0 || jobs > 1024) throw ValueError("build: --jobs must be in [0, 1024]");
  if (slices < 1 || slices > 100'000 || slice < 1 || slice > slices) throw ValueError("build: --shard K/N needs 1 <= K <= N");
}

IndexBuildReport BuildIndex(const IndexBuildOptions& options, const ProgressCallback& progress) {
  options.Check();
  const Stopwatch start;
  const std::vector<SourceStyle> styles = ListStyles(options.database);
  std::error_code ec;
  fs::create_directories(options.output, ec);
  if (ec) throw IoError(options.output.string() + ": cannot create the index folder: " + ec.message());
  const std::string parameters = BuildParametersJson(options).dump();
  const std::size_t per_shard = static_cast<std::size_t>(options.styles_per_shard);
  const std::size_t num_shards = (styles.size() + per_shard - 1) / per_shard;

  IndexBuildReport report;
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  json shard_rows = json::array();
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  std::size_t slice_styles = 0;
  for (std::size_t k = 0; k < num_shards; ++k) {
    if (k % options.slices == std::size_t(options.slice - 1)) slice_styles += std::min(styles.size(), (k + 1) * per_shard) - k * per_shard;
  }
  for (std::size_t k = 0; k < num_shards && !stop; ++k) {
    if (k % options.slices != std::size_t(options.slice - 1)) continue;
    const std::size_t first = k * per_shard, last = std::min(styles.size(), first + per_shard);
    // The signature is made of every source's content hash: a first pass hashes the sources (one
    // file in memory per thread, not the whole shard), the second computes the records.
    std::vector<std::uint64_t> hashes(last - first, 0);
    std::vector<std::string> read_errors(last - first);
    arena.execute([&] {
      tbb::parallel_for(std::size_t(first), last, [&](std::size_t i) {
        try {
          hashes[i - first] = Checksum64(ReadFileBytes(options.database / styles[i].path));
        } catch (const IoError& e) {
          read_errors[i - first] = e.what();
          hashes[i - first] = Checksum64(std::span<const std::uint8_t>());
        }
      });
    });
    std::string signature = parameters;
    for (std::size_t i = first; i < last; ++i) signature += "\n" + std::to_string(styles[i].style_id) + " " + styles[i].path + " " + ChecksumHex(hashes[i - first]);
    signature = ChecksumHex(Checksum64(std::span(reinterpret_cast<const std::uint8_t*>(signature.data()), signature.size())));
    const fs::path shard_path = options.output / ShardName(k);
    bool kept = false;
    if (fs::exists(shard_path, ec)) {
      try {
        kept = ReadIndexShardHeader(shard_path).inputs_signature == signature;
      } catch (const std::exception&) {
        kept = false;  // Unreadable: rebuilt.
      }
    }
    IndexShard shard;
    if (!kept) {
      std::vector<std::optional<StyleRecord>> records(last - first);
      arena.execute([&] {
        tbb::parallel_for(std::size_t(first), last, [&](std::size_t i) {
          if (stop) return;
          const std::size_t j = i - first;
          if (read_errors[j].empty()) {
            try {
              const std::string name = (options.database / styles[i].path).string();
              const std::vector<std::uint8_t> bytes = ReadFileBytes(options.database / styles[i].path);
              if (Checksum64(bytes) != hashes[j]) throw IoError(name + ": the file changed during the build");
              const HairModel model = ReadStrands(bytes, DetectStrandFormat(bytes, name), name);
              StyleRecord record = ComputeStyleRecord(model, options.features);
              record.style_id = styles[i].style_id;
              record.source_path = styles[i].path;
              record.content_hash = hashes[j];
              records[j] = std::move(record);
            } catch (const IoError& e) {
              read_errors[j] = e.what();
            } catch (const FormatError& e) {
              read_errors[j] = e.what();
            } catch (const ValueError& e) {
              read_errors[j] = e.what();
            }
          }
          const std::size_t finished = ++done;
          if (progress) {
            std::lock_guard lock(mutex);
            if (!progress(finished, slice_styles)) stop = true;
          }
        });
      });
      if (stop) break;
      json skipped = json::array();
      for (std::size_t j = 0; j < records.size(); ++j) {
        if (records[j]) shard.records.push_back(std::move(*records[j]));
        else skipped.push_back({{"path", styles[first + j].path}, {"reason", read_errors[j]}});
      }
      shard.build_parameters = parameters;
      shard.inputs_signature = signature;
      shard.skipped = skipped.dump();
      shard.sparse_styles = CountSparseStyles(shard.records);
      WriteIndexShard(shard_path, shard);
      ++report.shards_built;
    } else {
      shard = ReadIndexShardHeader(shard_path);
      done += last - first;
      if (progress) progress(done, slice_styles);
      ++report.shards_kept;
    }
    const json skipped = json::parse(shard.skipped.empty() ? "[]" : shard.skipped);
    for (const json& s : skipped) report.skipped.push_back({s.value("path", ""), s.value("reason", "")});
    const std::size_t indexed = (last - first) - skipped.size();
    report.styles_indexed += indexed;
    const std::uint64_t sparse = shard.sparse_styles;  // Counted before writing, or read from the kept shard's header.
    report.sparse += sparse;
    const auto shard_bytes = ReadFileBytes(shard_path);
    shard_rows.push_back({{"file", ShardName(k)}, {"first_style", first}, {"styles", indexed}, {"sparse", sparse}, {"bytes", shard_bytes.size()},
                          {"checksum", ChecksumHex(Checksum64(shard_bytes))}});
  }
  report.interrupted = stop.load();
  if (!report.interrupted) {
    json skipped = json::array();
    for (const SkippedStyle& s : report.skipped) skipped.push_back({{"path", s.path}, {"reason", s.reason}});
    json index{{"format", "hair-toolkit index"},
               {"version", kIndexFormatVersion},
               {"shard_format_version", kIndexShardVersionCurrent},
               {"database", fs::absolute(options.database).lexically_normal().string()},
               {"build_parameters", json::parse(parameters)},
               {"styles", report.styles_indexed},
               {"shards", shard_rows},
               {"skipped", skipped}};
    if (options.slices == 1) {
      WriteFileAtomically(options.output / "index.json", index.dump(1) + "\n");
    } else {
      index["slice"] = options.slice;
      index["slices"] = options.slices;
      index["total_shards"] = num_shards;
      WriteFileAtomically(options.output / SliceName(options.slice, options.slices), index.dump(1) + "\n");
    }
  }
  report.seconds = start.Seconds();
  return report;
}

}  // namespace hair
