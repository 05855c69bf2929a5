#include "retrieval/retrieve.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "base/errors.h"
#include "base/timer.h"
#include "index/stored_kdtree.h"
#include "retrieval/strand_distance.h"
#include "retrieval/top_k.h"

namespace hair {
namespace {

bool Within(double value, double reference, double low, double high) { return reference > 0 && value >= low * reference && value <= high * reference; }

}  // namespace

void RetrievalOptions::Check() const {
  if (top_k < 1 || top_k > 100'000) throw ValueError("retrieval: -k must be in [1, 10^5]");
  if (!(range_min > 0 && range_min <= range_max) || !(area_min > 0 && area_min <= area_max) || !(strands_range_min > 0 && strands_range_min <= strands_range_max)) {
    throw ValueError("retrieval: pruning windows must be positive with min <= max");
  }
  if (jobs < 0 || jobs > 1024) throw ValueError("retrieval: --jobs must be in [0, 1024]");
  if (align_rounds < 0 || align_rounds > 50) throw ValueError("retrieval: the alignment rounds must be in [0, 50]");
  if (!(align_match_distance > 0 && align_max_shift >= 0)) throw ValueError("retrieval: the alignment match distance must be positive and the shift limit not negative");
  if (!(exact_ratio >= 0 && exact_ratio < 1e6)) throw ValueError("retrieval: the exact-candidate ratio must be 0 (off) or positive");
  if (!(coarse_spread >= 0 && coarse_spread < 100)) throw ValueError("retrieval: the coarse spread must be in [0, 100) sample spacings");
  if (exact_candidates < 1 || fast_query_points < 1) throw ValueError("retrieval: the fast path needs at least one exact candidate and one query point");
  if (!(point_cap > 0 && point_cap <= 10)) throw ValueError("retrieval: the point cap must be in (0, 10] metres");
}

namespace {

// Eight lanes (GCC's vector extensions: two SSE registers on baseline x86-64, one AVX register in
// the AVX2 clone below), since GCC does not vectorise a float min reduction without -ffast-math.
typedef float Lanes __attribute__((vector_size(32)));
// In memory: plain floats (no 32-byte alignment assumed, aliasing them allowed).
typedef float StoredLanes __attribute__((vector_size(32), aligned(4), may_alias));
constexpr std::size_t kLanes = 8;

// The coarse samples as padded structure-of-arrays blocks; `cap2` per query point.
__attribute__((target_clones("avx2", "default"))) double CoarseSum(const OrientedPoints& query, const StoredLanes* blocks, std::size_t block_count, float cap2, float bias2) {
  double sum = 0;
  const Lanes cap = cap2 - Lanes{};
  for (std::size_t i = 0; i < query.size(); ++i) {
    const float* p = &query.positions[3 * i];
    const float* u = &query.tangents[3 * i];
    Lanes best = cap;
    for (std::size_t b = 0; b < block_count; ++b) {
      const StoredLanes* block = blocks + 6 * b;
      const Lanes x = block[0], y = block[1], z = block[2], tx = block[3], ty = block[4], tz = block[5];
      const Lanes dx = x - p[0], dy = y - p[1], dz = z - p[2];
      const Lanes d2 = dx * dx + dy * dy + dz * dz;
      const Lanes dot = tx * u[0] + ty * u[1] + tz * u[2];
      const Lanes candidate = dot > 0 ? d2 : cap;
      best = best < candidate ? best : candidate;
    }
    float smallest = best[0];
    for (std::size_t l = 1; l < kLanes; ++l) smallest = std::min(smallest, best[l]);
    sum += std::sqrt(double(smallest < cap2 ? std::max(0.0f, smallest - bias2) : smallest));
  }
  return sum;
}

// fn(c) for c = 0 .. n - 1, handed out in that order to the arena's threads (TBB's parallel_for
// splits the range, so a second thread would start halfway down a best-first list).
template <typename F>
void InOrder(tbb::task_arena& arena, std::size_t n, F&& fn) {
  std::atomic<std::size_t> next{0};
  const int workers = arena.max_concurrency();
  arena.execute([&] {
    tbb::parallel_for(0, workers, [&](int) {
      for (std::size_t c = next++; c < n; c = next++) fn(c);
    });
  });
}

}  // namespace

double CoarseSpread(const HairIndex& index, std::size_t i, double factor) {
  if (factor <= 0) return 0;
  const double n = double(index.sample_count(i)), c = double(index.coarse_count(i));
  return c > 0 && n > c ? factor * index.sample_spacing() * std::sqrt(n / c - 1) : 0.0;
}

double CoarseStrandDistance(const OrientedPoints& query, const OrientedPoints& coarse, double point_cap, double coarse_spread) {
  const std::size_t n = coarse.size(), block_count = (n + kLanes - 1) / kLanes;
  // Padding lanes have a zero tangent: compatible with nothing, they count the cap.
  std::vector<float> blocks(6 * kLanes * block_count, 0.0f);
  for (std::size_t j = 0; j < n; ++j) {
    float* block = &blocks[6 * kLanes * (j / kLanes) + j % kLanes];
    for (std::size_t k = 0; k < 3; ++k) {
      block[k * kLanes] = coarse.positions[3 * j + k];
      block[(3 + k) * kLanes] = coarse.tangents[3 * j + k];
    }
  }
  return CoarseSum(query, reinterpret_cast<const StoredLanes*>(blocks.data()), block_count, float(point_cap * point_cap), float(coarse_spread * coarse_spread));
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
    const double open = std::numeric_limits<double>::infinity();
    const bool cut = with_hull && query.hull_cut_below;
    // The width stays two-sided even when X_h is cut off below: one-sided, on the benchmark scenes
    // the true style fell out of the top 20 more often (bench-4: rank 1 -> 3, bench-6: 7 -> out,
    // in the 200-style, 10,000-strand index), as wider styles passed and covered the query better.
    if (!Within(sx, x_range, low, high) || (with_hull && !Within(sy, y_range, low, cut ? open : high))) continue;
    // A sparse style's rough mesh is tubes around a few strands: its area says nothing.
    if (with_hull && !(s.flags & kStyleSparse) && !Within(s.mesh_area, area, options.area_min, cut ? open : options.area_max)) continue;
    kept.push_back(i);
  }
  return kept;
}

RetrievalResult Retrieve(const HairIndex& index, const RetrievalQuery& query, const RetrievalOptions& options, const ProgressCallback& progress) {
  options.Check();
  if (query.strands.size() == 0) throw ValueError("retrieval: the query has no strand points");
  if (query.strands.tangents.size() != query.strands.positions.size()) throw ValueError("retrieval: query positions and tangents differ in length");
  const Stopwatch start;
  RetrievalResult result;
  result.styles = index.size();
  result.query_points = query.strands.size();
  std::vector<std::size_t> candidates = PruneByShape(index, query, options);
  result.candidates = candidates.size();
  result.seconds_prune = start.Seconds();
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);

  const bool fast = !options.exhaustive && candidates.size() > std::size_t(options.exact_candidates);
  if (fast || (options.best_first && candidates.size() > std::size_t(options.top_k))) {
    // Fast stage: a spread subset of the query against every candidate's coarse samples. (Every
    // k-th point instead did worse on average at 35,000 styles: recall@20 0.80 against 0.85 with
    // 300 exact candidates, 0.93 against 0.95 with 1,000; benchmarks/RESULTS.md.) Exhaustive
    // ranking uses it only for the order.
    const Stopwatch fast_start;
    const OrientedPoints few = CoarseSamples(query.strands, options.fast_query_points);
    std::vector<std::pair<double, std::size_t>> scores(candidates.size());
    arena.execute([&] {
      tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t c) {
        scores[c] = {CoarseStrandDistance(few, index.CoarseSamples(candidates[c]), options.point_cap, CoarseSpread(index, candidates[c], options.coarse_spread)), candidates[c]};
      });
    });
    std::size_t keep = !fast ? scores.size() : std::min(scores.size(), std::size_t(options.exact_candidates));
    if (fast && options.exact_ratio > 0) {
      // All within exact_ratio of the K-th best fast score, at least `keep`.
      std::sort(scores.begin(), scores.end());
      const double limit = options.exact_ratio * scores[std::min(scores.size(), std::size_t(options.top_k)) - 1].first;
      keep = std::max<std::size_t>(keep, std::size_t(std::upper_bound(scores.begin(), scores.end(), std::pair<double, std::size_t>{limit, ~std::size_t(0)}) - scores.begin()));
    } else {
      std::partial_sort(scores.begin(), scores.begin() + std::ptrdiff_t(keep), scores.end());
    }
    candidates.clear();
    for (std::size_t c = 0; c < keep; ++c) candidates.push_back(scores[c].second);
    // Best first lowers the top K's threshold soonest, so that the rest are abandoned early; in
    // index order neighbouring styles share shards and file pages (benchmarks/RESULTS.md).
    if (!options.best_first) std::sort(candidates.begin(), candidates.end());
    result.seconds_fast = fast_start.Seconds();
  }
  result.exact = candidates.size();

  const Stopwatch rank_start;
  TopK top(std::size_t(options.top_k));
  std::atomic<std::size_t> done{0}, abandoned{0};
  std::atomic<bool> stop{false};
  std::mutex progress_mutex, shift_mutex;
  std::map<std::size_t, std::array<float, 3>> shifts;
  InOrder(arena, candidates.size(), [&](std::size_t c) {
    if (stop) return;
    const std::size_t i = candidates[c];
    const StoredKdTree tree(index.ReadSamples(i));  // Stored in tree order: nothing to build.
    double distance = 0;
    if (options.align_rounds > 0) {
      const std::array<float, 3> shift = AlignQueryTranslation(query.strands, tree, options.align_rounds, options.align_match_distance, options.align_max_shift);
      distance = StrandDistance(Translated(query.strands, shift), tree, options.point_cap, top.Threshold());
      if (std::isfinite(distance)) {
        std::lock_guard lock(shift_mutex);
        shifts[i] = shift;
      }
    } else {
      distance = StrandDistance(query.strands, tree, options.point_cap, top.Threshold());
    }
    if (std::isfinite(distance)) top.Offer(i, distance);
    else ++abandoned;
    const std::size_t finished = ++done;
    if (progress) {
      std::lock_guard lock(progress_mutex);
      if (!progress(finished, candidates.size())) stop = true;
    }
  });
  if (stop) throw IoError("retrieval: stopped before every candidate was ranked");
  for (const auto& [distance, i] : top.Sorted()) {
    const StyleRecord& s = index.style(i);
    result.ranked.push_back({i, s.style_id, s.source_path, distance, distance / double(query.strands.size()), shifts.count(i) ? shifts[i] : std::array<float, 3>{0, 0, 0}});
  }
  result.abandoned = abandoned;
  result.seconds_rank = rank_start.Seconds();
  result.seconds_total = start.Seconds();
  return result;
}

}  // namespace hair
