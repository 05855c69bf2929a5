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
#include "indexer/oriented_point_kdtree.h"
#include "retrieval/strand_distance.h"

namespace hair {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

bool Within(double value, double reference, double low, double high) { return reference > 0 && value >= low * reference && value <= high * reference; }

// The best K so far, shared by the workers; its K-th distance only falls.
class TopK {
 public:
  explicit TopK(std::size_t k) : k_(k) {}
  double Threshold() const { return threshold_.load(std::memory_order_relaxed); }
  void Offer(std::size_t index, double distance) {
    std::lock_guard lock(mutex_);
    best_.push_back({distance, index});
    std::sort(best_.begin(), best_.end());
    if (best_.size() > k_) best_.pop_back();
    // Candidates tied with the K-th are still evaluated (ties go to the smaller index).
    if (best_.size() == k_) threshold_.store(best_.back().first, std::memory_order_relaxed);
  }
  std::vector<std::pair<double, std::size_t>> Sorted() const { return best_; }

 private:
  std::size_t k_;
  std::mutex mutex_;
  std::vector<std::pair<double, std::size_t>> best_;
  std::atomic<double> threshold_{std::numeric_limits<double>::infinity()};
};

}  // namespace

void RetrievalOptions::Check() const {
  if (top_k < 1 || top_k > 100'000) throw ValueError("retrieval: -k must be in [1, 10^5]");
  if (!(range_min > 0 && range_min <= range_max) || !(area_min > 0 && area_min <= area_max) || !(strands_range_min > 0 && strands_range_min <= strands_range_max)) {
    throw ValueError("retrieval: pruning windows must be positive with min <= max");
  }
  if (jobs < 0 || jobs > 1024) throw ValueError("retrieval: --jobs must be in [0, 1024]");
  if (!(point_cap > 0 && point_cap <= 10)) throw ValueError("retrieval: the point cap must be in (0, 10] metres");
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
  const std::vector<std::size_t> candidates = PruneByShape(index, query, options);
  result.candidates = candidates.size();
  result.seconds_prune = SecondsSince(start);

  const auto rank_start = Clock::now();
  TopK top(std::size_t(options.top_k));
  std::atomic<std::size_t> done{0}, abandoned{0};
  std::atomic<bool> stop{false};
  std::mutex progress_mutex;
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t c) {
      if (stop) return;
      const std::size_t i = candidates[c];
      const OrientedPointKdTree tree(index.ReadSamples(i));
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
