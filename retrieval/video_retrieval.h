// Retrieval for a video's query (the paper, section D), the policy on top of Retrieve(): the
// pruning bounds widened while they leave fewer than K styles, and the best styles' vote on each
// query strand's direction, with the query ranked again. Stage B of `hairrecon run` calls this.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "base/progress.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "index/hair_index.h"
#include "retrieval/retrieve.h"

namespace hair {

struct VideoRetrievalOptions {
  /// Retrieval with the query moved onto each candidate (6 rounds, at most 3 cm): the head frame
  /// from the landmarks is off the database's by up to centimetres. X_h's area bounds a style's
  /// rough-mesh area from below only: X_h holds only the hull the views saw and the masks call
  /// hair, so it under-measures the hair (on the end-to-end test's bob, 0.42 to 0.46 of the true
  /// style's rough-mesh area, against the paper's upper bound of 1.5), and whether the upper bound
  /// pruned the true style turned on whether X_h touched the frame's bottom edge in just over or
  /// just under half of the frames (benchmarks/RESULTS.md, "Reproducible runs").
  ///
  /// Each query point counts at most 2 cm (the library's default is 5 cm): on the rendered scenes
  /// half of a video's query points are more than 5 mm or 30 degrees off the true hair (0.48
  /// within, mean of 25 scenes), and with 5 cm those points weigh most in the ranking, favouring
  /// the fullest styles, near the most of them; with 2 cm the true style rose in the ranking on 9 of the 13 benchmark,
  /// profile and wear scenes that hold it and fell on none (benchmarks/RESULTS.md, "Every style
  /// ranked").
  RetrievalOptions retrieval = [] {
    RetrievalOptions o;
    o.align_rounds = 6;
    o.area_max = std::numeric_limits<double>::infinity();
    o.point_cap = 0.02;
    return o;
  }();
  /// An index of at most this many styles is ranked whole, without the pruning by X_h's size
  /// (`retrieval.prune` false: never pruned, whatever the size); 0, the default: always pruned,
  /// as the paper. X_h's size is the hair masks' and the head frame's scale's: on 5 of the 7
  /// glasses scenes the pruning kept 24 to 64 styles and not the true one, and ranking every style
  /// put it in the top 20 on 4 of those 5, the lines behind the head +0.031. But on the real
  /// webcam video the pruning is what keeps the shoulder-length styles out: ranked whole, the
  /// masks chose a bob hanging over his face, for his short hair (benchmarks/RESULTS.md, "Every
  /// style ranked"). Time: the default index's 1,000 styles rank whole in 1.1 to 1.5 s a round on
  /// 2 cores, 5,000 in 5.7 to 6.9 s (3 to 10 times the pruned).
  std::size_t rank_every_style_up_to = 0;
  /// X_h is as large as the head frame's scale says, and that scale is a few percent off (up to
  /// 15% on short videos: COLMAP's focal length). The paper's bounds prune to speed the ranking
  /// up, not to cut the answer short: while they leave fewer than K styles, they are widened by
  /// `widening_step` a step, up to `widening_steps` steps (1.1 and 4: about 1.46 times), and past
  /// that the query strands' own width prunes instead. Decided by the pruning alone (cheap).
  double widening_step = 1.1;
  int widening_steps = 4;
  /// After a first retrieval, the best this many styles vote on each query strand's direction,
  /// and the query is ranked again, for up to `direction_vote_rounds` rounds (until no strand
  /// flips; 0 votes: the crown-and-gravity estimate alone). The estimate fails where hair is pulled
  /// back (ponytails, buns): on bench-6 one round took the strands pointing against the truth from
  /// 92% to 0.5%.
  int direction_votes = 5;
  int direction_vote_rounds = 3;
  /// A vote counts a style's strand within this of a query point, metres.
  double vote_distance = 0.01;

  void Check() const;
};

struct VideoRetrievalResult {
  RetrievalResult retrieval;     // Of the final round; ranked is never empty.
  HairModel query;               // The query strands, with the strands the votes flipped reversed.
  bool pruned = true;            // Shape pruning ran (RetrievalOptions::prune).
  bool pruned_by_hull = false;   // X_h pruned (else the query strands' width did, where pruned).
  double widened = 1;            // The factor X_h's bounds were widened by.
  std::size_t kept = 0;          // Styles within the (widened) bounds.
  std::size_t flipped_by_votes = 0;
  std::vector<std::string> warnings;
};

/// Ranks `index`'s styles for `query` (3D strands in the head frame) pruned by `hull` (X_h; none:
/// by the strands), `hull_cut_below` as in RetrievalQuery. Deterministic. Throws ValueError naming
/// `index` when no style passes the pruning.
VideoRetrievalResult RetrieveForVideo(const HairIndex& index, HairModel query, const std::optional<TriangleMesh>& hull, bool hull_cut_below,
                                      const VideoRetrievalOptions& options, const ProgressCallback& progress = {});

}  // namespace hair
