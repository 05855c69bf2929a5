#include "retrieval/video_retrieval.h"

#include <algorithm>
#include <cmath>

#include "base/errors.h"
#include "formats/oriented_points.h"
#include "index/stored_kdtree.h"

namespace hair {

void VideoRetrievalOptions::Check() const {
  retrieval.Check();
  if (!(widening_step >= 1 && widening_step <= 2)) throw ValueError("retrieval: the widening step must be in [1, 2]");
  if (widening_steps < 0 || widening_steps > 20) throw ValueError("retrieval: the widening steps must be in [0, 20]");
  if (direction_votes < 0 || direction_votes > 100) throw ValueError("hair: the direction votes must be in [0, 100] styles");
  if (direction_vote_rounds < 0 || direction_vote_rounds > 20) throw ValueError("hair: the direction vote rounds must be in [0, 20]");
  if (!(vote_distance > 0 && vote_distance < 0.1)) throw ValueError("retrieval: the vote distance must be in (0, 0.1) metres");
}

namespace {

// The best `voters` styles vote, point by point, whether each query strand runs the way their
// nearest strands do (the crown-and-gravity estimate fails where a style is combed against it, as
// short hair combed back over the crown); a strand that most votes contradict is reversed in place.
std::size_t FlipByVotes(const HairIndex& index, const RetrievalResult& result, std::size_t voters, double vote_distance, HairModel& query) {
  std::vector<StoredKdTree> trees;
  std::vector<std::array<float, 3>> shifts;
  for (std::size_t v = 0; v < voters; ++v) {
    trees.emplace_back(index.ReadSamples(result.ranked[v].index));
    shifts.push_back(result.ranked[v].shift);
  }
  const float max_squared = float(vote_distance) * float(vote_distance);
  std::size_t flipped = 0;
  for (std::size_t s = 0; s < query.num_strands(); ++s) {
    double vote = 0;
    const std::uint32_t first = query.strand_offsets[s], last = query.strand_offsets[s + 1];
    for (std::uint32_t p = first; p + 1 < last; ++p) {
      const float* a = &query.points[3 * p];
      const float* b = &query.points[3 * (p + 1)];
      const float t[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      for (std::size_t v = 0; v < voters; ++v) {
        const float at[3] = {a[0] + shifts[v][0], a[1] + shifts[v][1], a[2] + shifts[v][2]};
        const auto nearest = trees[v].Nearest(at);
        if (nearest.index == OrientedPointKdTree::Neighbour::kNone || nearest.squared_distance > max_squared) continue;
        const float* u = &trees[v].points().tangents[3 * std::size_t(nearest.index)];
        vote += (t[0] * u[0] + t[1] * u[1] + t[2] * u[2]) > 0 ? 1 : -1;
      }
    }
    if (vote < 0) {
      for (std::uint32_t i = first, j = last - 1; i < j; ++i, --j)
        for (int k = 0; k < 3; ++k) std::swap(query.points[3 * i + std::size_t(k)], query.points[3 * j + std::size_t(k)]);
      ++flipped;
    }
  }
  return flipped;
}

}  // namespace

VideoRetrievalResult RetrieveForVideo(const HairIndex& index, HairModel query_strands, const std::optional<TriangleMesh>& hull, bool hull_cut_below,
                                      const VideoRetrievalOptions& options, const ProgressCallback& progress) {
  options.Check();
  VideoRetrievalResult out;
  out.query = std::move(query_strands);
  RetrievalQuery query;
  query.strands = SampleStrandsByArcLength(out.query, index.sample_spacing());
  if (hull && hull->num_faces() > 0) query.hull = *hull;
  query.hull_cut_below = hull_cut_below;
  // Widen X_h's bounds while they leave fewer than K styles; past the last step, prune by the strands.
  RetrievalOptions base = options.retrieval;
  if (index.size() <= options.rank_every_style_up_to) base.prune = false;
  RetrievalOptions retrieval_options = base;
  const std::size_t enough = std::min(std::size_t(std::max(1, base.top_k)), index.size());
  out.kept = PruneByShape(index, query, retrieval_options).size();
  for (int step = 0; step < options.widening_steps && base.prune && query.hull && out.kept < enough; ++step) {
    out.widened *= options.widening_step;
    retrieval_options.range_min = base.range_min / out.widened;
    retrieval_options.range_max = base.range_max * out.widened;
    retrieval_options.area_min = base.area_min / out.widened;
    retrieval_options.area_max = base.area_max * out.widened;
    out.kept = PruneByShape(index, query, retrieval_options).size();
  }
  if (base.prune && query.hull && out.kept < enough) {
    out.warnings.push_back("only " + std::to_string(out.kept) + " styles' rough meshes are within the widened pruning bounds of X_h; pruned by the query strands instead");
    query.hull.reset();
    retrieval_options = base;
    out.widened = 1;
  } else if (out.widened > 1) {
    out.warnings.push_back("X_h's pruning bounds were widened " + std::to_string(int(std::lround(100 * (out.widened - 1)))) + "% to keep " + std::to_string(out.kept) + " styles");
  }
  out.pruned = base.prune;
  out.pruned_by_hull = base.prune && query.hull.has_value();
  const auto retrieve = [&] {
    out.retrieval = Retrieve(index, query, retrieval_options, progress);
    if (out.retrieval.ranked.empty()) throw ValueError("hair: no style of " + index.path().string() + " passed the shape pruning");
  };
  retrieve();
  for (int round = 0; round < options.direction_vote_rounds && options.direction_votes > 0; ++round) {
    const std::size_t voters = std::min<std::size_t>(std::size_t(options.direction_votes), out.retrieval.ranked.size());
    const std::size_t flipped = FlipByVotes(index, out.retrieval, voters, options.vote_distance, out.query);
    out.flipped_by_votes += flipped;
    if (flipped == 0) break;
    query.strands = SampleStrandsByArcLength(out.query, index.sample_spacing());
    retrieve();
  }
  return out;
}

}  // namespace hair
