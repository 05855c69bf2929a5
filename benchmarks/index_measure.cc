// Measurements of the indexer (issue 4), printed for benchmarks/RESULTS.md:
//   per-stage time of a style record on one core (voxelise, level set, mesh, smoothing,
//   inner-layer removal, samples), rough-mesh vertices and samples per style;
//   k-d trees: build time against loading FLANN's serialised form, and the bytes each costs;
//   shard bytes per style, and what the samples cost in them.
// Usage: index_measure DATABASE [--styles N]   (a `hairindex synth` database)
#include <tbb/global_control.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "base/allocator_tuning.h"
#include "base/file_io.h"
#include "base/timer.h"
#include "benchmarks/measure_support.h"
#include "formats/strand_formats.h"
#include "index/index_shard.h"
#include "index/oriented_point_kdtree.h"
#include "index/stored_kdtree.h"
#include "indexer/style_record_builder.h"
#include "retrieval/oriented_point_grid.h"

using namespace hair;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  if (argc < 2) {
    std::fprintf(stderr, "usage: index_measure DATABASE [--styles N]\n");
    return 2;
  }
  const fs::path database = argv[1];
  std::size_t count = 48;
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--styles") == 0) count = std::strtoul(argv[i + 1], nullptr, 10);
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(database / "styles")) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  files.resize(std::min(files.size(), count));
  if (files.empty()) {
    std::fprintf(stderr, "%s: no styles/ folder with style files\n", database.c_str());
    return 3;
  }

  // One core: the per-stage times are not blurred by OpenVDB's own threads.
  tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  StyleRecordOptions options;
  RoughMeshReport sum;
  double read_seconds = 0, record_seconds = 0;
  std::vector<double> vertices, samples, strands;
  IndexShard shard;
  for (const fs::path& file : files) {
    Stopwatch start;
    const HairModel model = ReadHairModel(file);
    read_seconds += start.Seconds();
    start.Restart();
    RoughMeshReport report;
    StyleRecord record = ComputeStyleRecord(model, options, &report);
    record_seconds += start.Seconds();
    sum.attempts += report.attempts;
    sum.seconds_voxelise += report.seconds_voxelise;
    sum.seconds_level_set += report.seconds_level_set;
    sum.seconds_mesh += report.seconds_mesh;
    sum.seconds_smooth += report.seconds_smooth;
    sum.seconds_inner_layer += report.seconds_inner_layer;
    vertices.push_back(double(record.rough_mesh.num_vertices()));
    samples.push_back(double(record.samples.size()));
    strands.push_back(double(record.strand_count));
    record.style_id = shard.records.size();
    record.source_path = file.filename().string();
    shard.records.push_back(std::move(record));
  }
  const double n = double(files.size());
  std::printf("# index_measure\n\n%zu styles of %s (median %.0f strands), one core\n\n", files.size(), database.c_str(), Percentile(strands, 0.5));
  std::printf("## Style record, per style\n\nread %.1f ms; record %.1f ms: rough mesh %.1f ms in %.2f builds (voxelise %.1f, level set %.1f, mesh %.1f, smoothing %.1f, "
              "inner layer %.1f ms), the rest (samples, metadata) %.1f ms\n",
              1e3 * read_seconds / n, 1e3 * record_seconds / n,
              1e3 * (sum.seconds_voxelise + sum.seconds_level_set + sum.seconds_mesh + sum.seconds_smooth + sum.seconds_inner_layer) / n, sum.attempts / n,
              1e3 * sum.seconds_voxelise / n, 1e3 * sum.seconds_level_set / n, 1e3 * sum.seconds_mesh / n, 1e3 * sum.seconds_smooth / n, 1e3 * sum.seconds_inner_layer / n,
              1e3 * (record_seconds - (sum.seconds_voxelise + sum.seconds_level_set + sum.seconds_mesh + sum.seconds_smooth + sum.seconds_inner_layer)) / n);
  std::printf("rough-mesh vertices: min %.0f, median %.0f, max %.0f; samples: min %.0f, median %.0f, max %.0f\n\n", *std::min_element(vertices.begin(), vertices.end()),
              Percentile(vertices, 0.5), *std::max_element(vertices.begin(), vertices.end()), *std::min_element(samples.begin(), samples.end()), Percentile(samples, 0.5),
              *std::max_element(samples.begin(), samples.end()));

  // Shard bytes, and the part the samples take (the same shard without them).
  const fs::path temporary = fs::temp_directory_path() / ("index_measure_" + std::to_string(::getpid()));
  fs::create_directories(temporary);
  WriteIndexShard(temporary / "full.h5", shard);
  const double full_bytes = double(fs::file_size(temporary / "full.h5"));
  IndexShard without = shard;
  for (StyleRecord& r : without.records) r.samples = OrientedPoints();
  WriteIndexShard(temporary / "without.h5", without);
  const double without_bytes = double(fs::file_size(temporary / "without.h5"));
  double total_samples = 0;
  for (double s : samples) total_samples += s;
  std::printf("## Shard bytes\n\n%.1f kB per style: samples %.1f kB (%.2f bytes per sample; 24 as float32), the rest (rough mesh, metadata) %.1f kB\n\n",
              full_bytes / n / 1e3, (full_bytes - without_bytes) / n / 1e3, (full_bytes - without_bytes) / total_samples, without_bytes / n / 1e3);

  // k-d trees: rebuild on load against FLANN's serialised form. The shard is read back, as a
  // retrieval would: the trees are over the stored (quantised) samples.
  const IndexShard stored = ReadIndexShard(temporary / "full.h5");
  fs::remove_all(temporary);
  double build_seconds = 0, load_seconds = 0, serialised_bytes = 0, query_seconds = 0;
  std::size_t queries = 0;
  for (const StyleRecord& r : stored.records) {
    Stopwatch start;
    const OrientedPointKdTree tree(r.samples);
    build_seconds += start.Seconds();
    const std::vector<std::uint8_t> bytes = tree.Serialize();
    serialised_bytes += double(bytes.size());
    start.Restart();
    const OrientedPointKdTree loaded(r.samples, bytes, r.source_path);
    load_seconds += start.Seconds();
    // Queries: the style's own samples, offset by 5 mm (a query near the style, as in retrieval).
    start.Restart();
    for (std::size_t j = 0; j < r.samples.size(); j += 7) {
      const float* p = &r.samples.positions[3 * j];
      const float q[3] = {p[0] + 0.005f, p[1], p[2]};
      volatile auto found = loaded.NearestCompatible(q, &r.samples.tangents[3 * j]).index;
      (void)found;
      ++queries;
    }
    query_seconds += start.Seconds();
  }
  // The stored k-d tree (the samples as read are in its order: nothing to build), the same queries.
  double stored_query_seconds = 0;
  for (const StyleRecord& r : stored.records) {
    const StoredKdTree tree(r.samples);
    const Stopwatch start;
    for (std::size_t j = 0; j < r.samples.size(); j += 7) {
      const float* p = &r.samples.positions[3 * j];
      const float q[3] = {p[0] + 0.005f, p[1], p[2]};
      volatile auto found = tree.NearestCompatible(q, &r.samples.tangents[3 * j]).index;
      (void)found;
    }
    stored_query_seconds += start.Seconds();
  }
  // The uniform grid of the retrieval layer, for comparison (build and the same queries).
  double grid_build_seconds = 0, grid_query_seconds = 0;
  for (const StyleRecord& r : stored.records) {
    Stopwatch start;
    const OrientedPointGrid grid(r.samples, 0.01f);
    grid_build_seconds += start.Seconds();
    start.Restart();
    for (std::size_t j = 0; j < r.samples.size(); j += 7) {
      const float* p = &r.samples.positions[3 * j];
      const float q[3] = {p[0] + 0.005f, p[1], p[2]};
      volatile float found = grid.NearestCompatible(q, &r.samples.tangents[3 * j], 1.0f);
      (void)found;
    }
    grid_query_seconds += start.Seconds();
  }
  std::printf("## k-d trees (FLANN single k-d tree, leaf size 12)\n\nbuild %.2f ms per style; load from FLANN's serialised form %.2f ms per style; serialised form "
              "%.1f kB per style (%.1f bytes per sample; the stored samples take %.2f)\n",
              1e3 * build_seconds / n, 1e3 * load_seconds / n, serialised_bytes / n / 1e3, serialised_bytes / total_samples, (full_bytes - without_bytes) / total_samples);
  std::printf("nearest compatible sample, 5 mm off the style: %.2f us per query (%zu queries)\n", 1e6 * query_seconds / double(queries), queries);
  std::printf("stored k-d tree (the shard's sample order, leaf size 8): no build, %.2f us per query\n", 1e6 * stored_query_seconds / double(queries));
  std::printf("for comparison, retrieval's uniform grid (1 cm cells): build %.2f ms per style, %.2f us per query\n", 1e3 * grid_build_seconds / n,
              1e6 * grid_query_seconds / double(queries));
  return 0;
}
