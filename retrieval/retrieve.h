// Retrieval (the paper, section D): prune the index by the rough hair shape, rank what is left by
// the strand distance (Eq. 1), keep the top K.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/progress.h"
#include "formats/mesh.h"
#include "formats/oriented_points.h"
#include "index/hair_index.h"

namespace hair {

struct RetrievalQuery {
  /// 3D query strands as points with unit tangents (root to tip), in the head frame, metres;
  /// sampled at about the index's sample spacing.
  OrientedPoints strands;
  /// The rough hair shape X_h (the visual hull's hair part), when there is one.
  std::optional<TriangleMesh> hull;
  /// X_h is cut off below (the frames did not see the hair's lower end, as in a close selfie of
  /// long hair): a style may be taller and larger than it, so the y-range and area tests only
  /// bound them from below.
  bool hull_cut_below = false;
};

struct RetrievalOptions {
  int top_k = 20;
  /// Prune by shape before ranking (the paper): a style is kept when its rough mesh's x-range and
  /// y-range are within [range_min, range_max] times X_h's and its area within [area_min,
  /// area_max] times X_h's.
  bool prune = true;
  double range_min = 0.8, range_max = 1.2;
  double area_min = 0.8, area_max = 1.5;
  /// Without X_h, the query strands' own x-range (width) stands in for it, in a wider window: a
  /// hundred strands seen from the front span less than the hair (measured on procedural styles:
  /// 1.1 to 1.4 times less wide), and their height says little (a ponytail hangs out of view,
  /// up to 5 times the visible height), so neither the y-range nor the area is tested.
  double strands_range_min = 0.8, strands_range_max = 1.6;
  /// The most one query point counts in Eq. 1, metres (see StrandDistance): a few centimetres,
  /// above the distances between similar styles, so that wrongly oriented strands (no compatible
  /// point nearby) cannot outweigh the rest.
  double point_cap = 0.05;
  /// The fast path: a first stage ranks every candidate by Eq. 1 between `fast_query_points` of
  /// the query's points and the style's coarse samples (at most 2,048, held in memory), and only
  /// the best go on to the exact Eq. 1. `exhaustive` ranks every candidate exactly
  /// (the baseline the fast path's recall is measured against).
  bool exhaustive = false;
  /// The minimum; with `exact_ratio`, more. Measured at 35,000 styles (benchmarks/RESULTS.md, 200
  /// queries): at least 300 and all within 2.2 of the K-th best fast score gave recall@20 0.997 at
  /// 0.79 s p50 (a median 2,660 exact candidates); 1.8: 0.983 at 0.53 s; 2.6: 0.9995 at 0.90 s. A
  /// fixed 1,000 gave 0.95 (40 queries).
  int exact_candidates = 300;
  /// With `exact_ratio` > 0, every candidate whose fast-stage score is within `exact_ratio` times
  /// the K-th best fast score is ranked exactly too. Queries whose candidates are alike (long hair
  /// against thousands of long styles, whose exact distances differ by a few per cent) need
  /// thousands of exact candidates and get them; the rest stay fast.
  double exact_ratio = 2.2;
  int fast_query_points = 128;
  /// Rank the exact candidates in the fast stage's order, best first (with `exhaustive` too: the
  /// fast stage then only orders them), so that the top K's threshold falls soonest and the rest
  /// are abandoned sooner; false: in index order. The result is the same either way.
  bool best_first = true;
  /// The fast stage's correction for the coarse samples' spacing, in sample spacings (0: none):
  /// see CoarseStrandDistance. Without it the fast stage ranked short styles (nearly every sample
  /// kept) above long ones (one in 15 kept): recall@20 0.946 -> 0.964 with 1,000 exact candidates.
  double coarse_spread = 0.5;
  /// Before the exact Eq. 1, move the query onto each exact candidate by the translation that
  /// fits it best (AlignQueryTranslation: this many rounds, matches within `align_match_distance`,
  /// at most `align_max_shift` metres); 0 rounds: no move (the query's head frame is trusted).
  /// A reconstruction's head frame comes from landmarks and is a few millimetres to centimetres
  /// off the database's (benchmarks/RESULTS.md, stage A).
  int align_rounds = 0;
  double align_match_distance = 0.02, align_max_shift = 0.03;
  /// Worker threads; 0 uses every core.
  int jobs = 0;

  void Check() const;
};

struct RankedStyle {
  std::size_t index = 0;    // In the HairIndex.
  std::uint64_t style_id = 0;
  std::string source_path;
  double distance = 0;      // Eq. 1, metres (sum over the query points).
  double mean_distance = 0; // distance / query points, metres.
  std::array<float, 3> shift{0, 0, 0};  // The translation applied to the query (align_rounds > 0).
};

struct RetrievalResult {
  std::vector<RankedStyle> ranked;  // Best first; ties by index.
  std::size_t styles = 0;           // In the index.
  std::size_t candidates = 0;       // After pruning.
  std::size_t exact = 0;            // Candidates ranked by the exact Eq. 1 (all of them when exhaustive).
  std::size_t abandoned = 0;        // Candidates whose partial sum passed the K-th best (exact).
  std::size_t query_points = 0;
  double seconds_prune = 0, seconds_fast = 0, seconds_rank = 0, seconds_total = 0;
};

/// The fast stage's score of one style: Eq. 1 from `query` (a few of the query's points) to the
/// style's coarse samples, each point capped at `point_cap`, brute force. Metres.
/// `coarse_spread` (metres) is taken off each point's squared distance, in quadrature: the coarse
/// samples of a long style are farther apart than those of a short one, which alone would rank
/// short styles first.
double CoarseStrandDistance(const OrientedPoints& query, const OrientedPoints& coarse, double point_cap, double coarse_spread = 0);
/// How far style i's coarse samples typically are from the sample nearest a point, metres: a
/// style thinned from n samples to c coarse ones has them about sqrt(n / c) sample spacings
/// apart; `factor` (RetrievalOptions::coarse_spread) scales it; 0 gives 0.
double CoarseSpread(const HairIndex& index, std::size_t i, double factor);

/// Styles kept by pruning, in index order.
std::vector<std::size_t> PruneByShape(const HairIndex& index, const RetrievalQuery& query, const RetrievalOptions& options);

/// Deterministic. Exhaustive: every candidate's Eq. 1 distance is computed (or abandoned once it
/// cannot enter the top K), in parallel; otherwise the fast stage chooses which candidates are.
/// `progress` is called with exact candidates done / total.
RetrievalResult Retrieve(const HairIndex& index, const RetrievalQuery& query, const RetrievalOptions& options, const ProgressCallback& progress = {});

}  // namespace hair
