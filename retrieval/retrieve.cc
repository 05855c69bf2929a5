#include "retrieval/retrieve.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include "formats/errors.h"
#include "indexer/stored_kdtree.h"
#include "retrieval/strand_distance.h"
#include "retrieval/top_k.h"

namespace hair {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

bool Within(double value, double reference, double low, double high) { return reference > 0 && value >= low * reference && value <= high * reference; }

}  // namespace

void RetrievalOptions::Check() const {
  if (top_k < 1 || top_k > 100'000) throw ValueError("retrieval: -k must be in [1, 10^5]");
  if (!(range_min > 0 && range_min <= range_max) || !(area_min > 0 && area_min <= area_max) || !(strands_range_min > 0 && strands_range_min <= strands_range_max)) {
    throw ValueError("retrieval: pruning windows must be positive with min <= max");
  }
  if (jobs < 0 || jobs > 1024) throw ValueError("retrieval: --jobs must be in [0, 1024]");
  if (exact_candidates < 1 || fast_query_points < 1) throw ValueError("retrieval: the fast path needs at least one exact candidate and one query point");
  if (!(point_cap > 0 && point_cap <= 10)) throw ValueError("retrieval: the point cap must be in (0, 10] metres");
}

double CoarseStrandDistance(const OrientedPoints& query, const OrientedPoints& coarse, double point_cap) {
  // Structure of arrays, so that the inner loop vectorises.
  const std::size_t n = coarse.size();
  std::vector<float> soa(6 * n);
  float* x = soa.data();
  float* y = x + n;
  float* z = y + n;
  float* tx = z + n;
  float* ty = tx + n;
  float* tz = ty + n;
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = coarse.positions[3 * j], y[j] = coarse.positions[3 * j + 1], z[j] = coarse.positions[3 * j + 2];
    tx[j] = coarse.tangents[3 * j], ty[j] = coarse.tangents[3 * j + 1], tz[j] = coarse.tangents[3 * j + 2];
  }
  const float cap2 = float(point_cap * point_cap);
  double sum = 0;
  for (std::size_t i = 0; i < query.size(); ++i) {
    const float px = query.positions[3 * i], py = query.positions[3 * i + 1], pz = query.positions[3 * i + 2];
    const float ux = query.tangents[3 * i], uy = query.tangents[3 * i + 1], uz = query.tangents[3 * i + 2];
    float best = cap2;
    for (std::size_t j = 0; j < n; ++j) {
      const float dx = x[j] - px, dy = y[j] - py, dz = z[j] - pz;
      const float d2 = dx * dx + dy * dy + dz * dz;
      const bool compatible = tx[j] * ux + ty[j] * uy + tz[j] * uz > 0;
      best = std::min(best, compatible ? d2 : cap2);
    }
    sum += std::sqrt(double(best));
  }
  return sum;
}

std::vector<std::size_t> PruneByShape(const HairIndex& index, const RetrievalQuery& query, const RetrievalOptions& options) {
  std::vector<std::size_t> kept;
  if (!options.prune) {
    for (std::size_t i = 0; i < index.size(); ++i) kept.push_back(i);
    return kept;
  }
  std::array<float, 6> box{};
  double area = 0;
  const bool with_hull = query.hull && query.hull->num_vertices() > 0;
  if (with_hull) {
    box = MeshBounds(*query.hull);
    area = SurfaceArea(*query.hull);
  } else {
    box = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(),
           std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()};
    for (std::size_t i = 0; i < query.strands.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        box[k] = std::min(box[k], query.strands.positions[3 * i + k]);
        box[3 + k] = std::max(box[3 + k], query.strands.positions[3 * i + k]);
      }
    }
  }
  const double x_range = double(box[3]) - box[0], y_range = double(box[4]) - box[1];
  const double low = with_hull ? options.range_min : options.strands_range_min, high = with_hull ? options.range_max : options.strands_range_max;
  for (std::size_t i = 0; i < index.size(); ++i) {
    const StyleRecord& s = index.style(i);
    const double sx = double(s.mesh_bounds[3]) - s.mesh_bounds[0], sy = double(s.mesh_bounds[4]) - s.mesh_bounds[1];
    if (!Within(sx, x_range, low, high) || (with_hull && !Within(sy, y_range, low, high))) continue;
    // A sparse style's rough mesh is tubes around a few strands: its area says nothing.
    if (with_hull && !(s.flags & kStyleSparse) && !Within(s.mesh_area, area, options.area_min, options.area_max)) continue;
    kept.push_back(i);
  }
  return kept;
}

RetrievalResult Retrieve(const HairIndex& index, const RetrievalQuery& query, const RetrievalOptions& options, const ProgressCallback& progress) {
  options.Check();
  if (query.strands.size() == 0) throw ValueError("retrieval: the query has no strand points");
  if (query.strands.tangents.size() != query.strands.positions.size()) throw ValueError("retrieval: query positions and tangents differ in length");
  const auto start = Clock::now();
  RetrievalResult result;
  result.styles = index.size();
  result.query_points = query.strands.size();
  std::vector<std::size_t> candidates = PruneByShape(index, query, options);
  result.candidates = candidates.size();
  result.seconds_prune = SecondsSince(start);
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);

  if (!options.exhaustive && candidates.size() > std::size_t(options.exact_candidates)) {
    // Fast stage: a spread subset of the query against every candidate's coarse samples.
    const auto fast_start = Clock::now();
    const OrientedPoints few = CoarseSamples(query.strands, options.fast_query_points);
    std::vector<std::pair<double, std::size_t>> scores(candidates.size());
    arena.execute([&] {
      tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t c) {
        scores[c] = {CoarseStrandDistance(few, index.CoarseSamples(candidates[c]), options.point_cap), candidates[c]};
      });
    });
    std::partial_sort(scores.begin(), scores.begin() + options.exact_candidates, scores.end());
    candidates.clear();
    for (int c = 0; c < options.exact_candidates; ++c) candidates.push_back(scores[std::size_t(c)].second);
    std::sort(candidates.begin(), candidates.end());
    result.seconds_fast = SecondsSince(fast_start);
  }
  result.exact = candidates.size();

  const auto rank_start = Clock::now();
  TopK top(std::size_t(options.top_k));
  std::atomic<std::size_t> done{0}, abandoned{0};
  std::atomic<bool> stop{false};
  std::mutex progress_mutex;
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t c) {
      if (stop) return;
      const std::size_t i = candidates[c];
      const StoredKdTree tree(index.ReadSamples(i));  // Stored in tree order: nothing to build.
      const double distance = StrandDistance(query.strands, tree, options.point_cap, top.Threshold());
      if (std::isfinite(distance)) top.Offer(i, distance);
      else ++abandoned;
      const std::size_t finished = ++done;
      if (progress) {
        std::lock_guard lock(progress_mutex);
        if (!progress(finished, candidates.size())) stop = true;
      }
    });
  });
  if (stop) throw IoError("retrieval: stopped before every candidate was ranked");
  for (const auto& [distance, i] : top.Sorted()) {
    const StyleRecord& s = index.style(i);
    result.ranked.push_back({i, s.style_id, s.source_path, distance, distance / double(query.strands.size())});
  }
  result.abandoned = abandoned;
  result.seconds_rank = SecondsSince(rank_start);
  result.seconds_total = SecondsSince(start);
  return result;
}

}  // namespace hair
