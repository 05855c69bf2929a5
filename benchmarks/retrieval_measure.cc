// Measurements of retrieval (issue 5), printed for benchmarks/RESULTS.md: for video-like queries
// made from styles of the index (or from other styles), the fast path's latency and its recall@20
// against exhaustive exact ranking (the exact path's latency alongside, in the same run), and the
// hit rates of the true style.
// Usage: retrieval_measure INDEX [--queries N] [--exhaustive-every K] [--exact-candidates N] [--fast-query-points N]
//                          [--exact-ratio R] [--coarse-spread S] [--sweep E1[@R1],E2[@R2],...] [--new DB2] [--no-hull]
//                          [--only Q1,Q2,...]
//   --sweep: also the fast path with these exact-candidate minimums E, each with the ratio R
//            (0: a fixed count; without @R, --exact-ratio's), on the queries ranked exhaustively.
//   INDEX's database folder (index.json "database") must hold the style files; --new DB2 makes
//   the queries from DB2's styles instead (not in the index: truth is the exhaustive top 1).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "base/allocator_tuning.h"
#include "base/timer.h"
#include "benchmarks/measure_support.h"
#include "formats/strand_formats.h"
#include "index/hair_index.h"
#include "index/style_record.h"
#include "indexer/rough_mesh.h"
#include "retrieval/query_maker.h"
#include "retrieval/retrieve.h"

using namespace hair;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  if (argc < 2) {
    std::fprintf(stderr, "usage: retrieval_measure INDEX [--queries N] [--exhaustive-every K] [--new DB2] [--no-hull]\n");
    return 2;
  }
  const fs::path index_path = argv[1];
  int queries = 100, exhaustive_every = 1, exact_candidates = RetrievalOptions().exact_candidates, fast_query_points = RetrievalOptions().fast_query_points;
  bool hull = true;
  fs::path new_styles;
  // Each: {exact candidates (the minimum), exact ratio}.
  std::vector<std::pair<int, double>> sweep;
  std::set<int> only;  // --only: these query numbers of the N (to look again at a few).
  double coarse_spread = RetrievalOptions().coarse_spread, exact_ratio = RetrievalOptions().exact_ratio;
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--queries") == 0 && i + 1 < argc) queries = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--exhaustive-every") == 0 && i + 1 < argc) exhaustive_every = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--new") == 0 && i + 1 < argc) new_styles = argv[++i];
    else if (std::strcmp(argv[i], "--no-hull") == 0) hull = false;
    else if (std::strcmp(argv[i], "--exact-candidates") == 0 && i + 1 < argc) exact_candidates = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--sweep") == 0 && i + 1 < argc) {
      // More exact-candidate minimums, comma-separated, each with @ratio or not, each measured on
      // the same queries.
      for (const char* p = argv[++i]; *p;) {
        const int count = std::atoi(p);
        while (*p && *p != ',' && *p != '@') ++p;
        sweep.push_back({count, *p == '@' ? std::atof(++p) : -1.0});
        while (*p && *p != ',') ++p;
        if (*p == ',') ++p;
      }
    }
    else if (std::strcmp(argv[i], "--fast-query-points") == 0 && i + 1 < argc) fast_query_points = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
      for (const char* p = argv[++i]; *p;) {
        only.insert(std::atoi(p));
        while (*p && *p != ',') ++p;
        if (*p == ',') ++p;
      }
    }
    else if (std::strcmp(argv[i], "--exact-ratio") == 0 && i + 1 < argc) exact_ratio = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--coarse-spread") == 0 && i + 1 < argc) coarse_spread = std::atof(argv[++i]);

  }
  const Stopwatch open_start;
  const HairIndex index(index_path);
  const double open_seconds = open_start.Seconds();
  const double open_megabytes = PeakMegabytes();
  std::vector<fs::path> new_files;
  if (!new_styles.empty()) {
    for (const auto& entry : fs::directory_iterator(new_styles / "styles")) new_files.push_back(entry.path());
    std::sort(new_files.begin(), new_files.end());
  }
  RetrievalOptions fast;
  fast.exact_candidates = exact_candidates;
  fast.fast_query_points = fast_query_points;
  fast.coarse_spread = coarse_spread;
  fast.exact_ratio = exact_ratio;
  RetrievalOptions exhaustive = fast;
  exhaustive.exhaustive = true;
  std::vector<double> fast_seconds, exhaustive_seconds, recalls, fast_stage_seconds, candidates, exact_counts;
  std::vector<std::vector<double>> sweep_seconds(sweep.size()), sweep_recalls(sweep.size());
  int without_visible_strands = 0, ranked_queries = 0;
  int top1 = 0, top20 = 0, pruned_true = 0, compared = 0, exhaustive_top1 = 0, exhaustive_top20 = 0, new_top1_agree = 0;
  for (int q = 0; q < queries; ++q) {
    if (!only.empty() && !only.count(q)) continue;
    // Queries spread over the index (or over the new styles).
    std::size_t truth = 0;
    HairModel style;
    TriangleMesh rough;
    if (new_files.empty()) {
      truth = std::size_t((double(q) + 0.5) * double(index.size()) / queries);
      style = ReadHairModel(fs::path(index.database()) / index.style(truth).source_path);
      rough = index.ReadRoughMesh(truth);
    } else {
      style = ReadHairModel(new_files[std::size_t(q) % new_files.size()]);
      rough = BuildRoughHairMesh(style, RoughMeshOptions());
    }
    QueryMakerOptions maker;
    maker.seed = 1000 + std::uint64_t(q);
    maker.sample_spacing = index.sample_spacing();
    MadeQuery made = MakeVideoLikeQuery(style, rough, maker);
    if (!hull) made.query.hull.reset();
    if (made.query.strands.size() == 0) {
      ++without_visible_strands;  // Nothing of the style is seen within the azimuths (a few guide strands at the back).
      continue;
    }
    const RetrievalResult a = Retrieve(index, made.query, fast);
    ++ranked_queries;
    fast_seconds.push_back(a.seconds_total);
    fast_stage_seconds.push_back(a.seconds_fast);
    exact_counts.push_back(double(a.exact));
    candidates.push_back(double(a.candidates));
    auto rank_of = [&](const RetrievalResult& r, std::size_t i) {
      return std::find_if(r.ranked.begin(), r.ranked.end(), [&](const RankedStyle& s) { return s.index == i; }) - r.ranked.begin();
    };
    if (new_files.empty()) {
      top1 += rank_of(a, truth) == 0;
      top20 += rank_of(a, truth) < 20;
      const auto kept = PruneByShape(index, made.query, fast);
      pruned_true += std::binary_search(kept.begin(), kept.end(), truth);
    }
    if (exhaustive_every > 0 && q % exhaustive_every == 0) {
      const RetrievalResult b = Retrieve(index, made.query, exhaustive);
      exhaustive_seconds.push_back(b.seconds_total);
      std::set<std::size_t> truth20;
      for (const RankedStyle& s : b.ranked) truth20.insert(s.index);
      int common = 0;
      for (const RankedStyle& s : a.ranked) common += truth20.count(s.index) ? 1 : 0;
      recalls.push_back(truth20.empty() ? 1.0 : double(common) / double(truth20.size()));
      for (std::size_t k = 0; k < sweep.size(); ++k) {
        RetrievalOptions other = fast;
        other.exact_candidates = sweep[k].first;
        if (sweep[k].second >= 0) other.exact_ratio = sweep[k].second;
        const RetrievalResult c = Retrieve(index, made.query, other);
        int found = 0;
        for (const RankedStyle& s : c.ranked) found += truth20.count(s.index) ? 1 : 0;
        sweep_seconds[k].push_back(c.seconds_total);
        sweep_recalls[k].push_back(truth20.empty() ? 1.0 : double(found) / double(truth20.size()));
      }
      // Where the fast stage put the exhaustive top 20 (the exact candidates needed), and how close
      // the 20th is to the 21st-best exact distance the fast path found instead.
      std::size_t deepest = 0;
      {
        const OrientedPoints few = CoarseSamples(made.query.strands, fast.fast_query_points);
        std::vector<std::pair<double, std::size_t>> scores;
        for (std::size_t i : PruneByShape(index, made.query, fast)) scores.push_back({CoarseStrandDistance(few, index.CoarseSamples(i), fast.point_cap, CoarseSpread(index, i, fast.coarse_spread)), i});
        std::sort(scores.begin(), scores.end());
        for (std::size_t r = 0; r < scores.size(); ++r)
          if (truth20.count(scores[r].second)) deepest = r + 1;
      }
      std::fprintf(stderr, "query %d (style %zu): %zu candidates, recall@20 %.2f, fast top %zu exhaustive top %zu, exhaustive top 20 within the fast stage's first %zu, 20th distance exhaustive %.5f fast %.5f\n",
                   q, truth, a.candidates, recalls.back(), a.ranked.empty() ? 0 : a.ranked[0].index, b.ranked.empty() ? 0 : b.ranked[0].index, deepest,
                   b.ranked.empty() ? 0.0 : b.ranked.back().mean_distance, a.ranked.empty() ? 0.0 : a.ranked.back().mean_distance);
      ++compared;
      if (new_files.empty()) {
        exhaustive_top1 += rank_of(b, truth) == 0;
        exhaustive_top20 += rank_of(b, truth) < 20;
      } else if (!a.ranked.empty() && !b.ranked.empty()) {
        new_top1_agree += a.ranked[0].index == b.ranked[0].index;
      }
    }
    if ((q + 1) % 10 == 0) std::fprintf(stderr, "%d/%d queries\n", q + 1, queries);
  }
  std::printf("# retrieval_measure\n\nindex %s: %zu styles, opened in %.2f s, %.0f MB resident after opening; queries: %d made from %s, %s\n\n", index_path.c_str(),
              index.size(), open_seconds, open_megabytes, queries, new_files.empty() ? "the index's own styles" : new_styles.c_str(), hull ? "with X_h" : "without X_h");
  if (without_visible_strands > 0) std::printf("queries left out because no strand of the style is visible: %d\n", without_visible_strands);
  std::printf("candidates after pruning: median %.0f, p95 %.0f; ranked exactly by the fast path: median %.0f, p95 %.0f\n", Percentile(candidates, 0.5), Percentile(candidates, 0.95),
              Percentile(exact_counts, 0.5), Percentile(exact_counts, 0.95));
  std::printf("fast path (%d query points against the coarse samples corrected by %.2f spacings; at least %d exact candidates and all within %.2f of the K-th fast score): p50 %.3f s, p95 %.3f s (fast stage p50 %.3f s)\n",
              fast.fast_query_points, fast.coarse_spread, fast.exact_candidates, fast.exact_ratio, Percentile(fast_seconds, 0.5), Percentile(fast_seconds, 0.95), Percentile(fast_stage_seconds, 0.5));
  if (compared > 0) {
    std::printf("exhaustive exact, %d of the queries: p50 %.3f s, p95 %.3f s; speed-up at p50 %.1fx\n", compared, Percentile(exhaustive_seconds, 0.5),
                Percentile(exhaustive_seconds, 0.95), Percentile(exhaustive_seconds, 0.5) / std::max(1e-9, Percentile(fast_seconds, 0.5)));
    double mean = 0;
    for (double r : recalls) mean += r / double(recalls.size());
    std::printf("fast-path recall@20 against exhaustive: mean %.4f, min %.2f, queries with recall 1: %zu of %d\n", mean, *std::min_element(recalls.begin(), recalls.end()),
                std::size_t(std::count(recalls.begin(), recalls.end(), 1.0)), compared);
    for (std::size_t k = 0; k < sweep.size(); ++k) {
      double m = 0;
      for (double r : sweep_recalls[k]) m += r / double(sweep_recalls[k].size());
      std::printf("  with at least %d exact candidates, ratio %.2f: recall@20 mean %.4f, min %.2f; p50 %.3f s, p95 %.3f s\n", sweep[k].first, sweep[k].second >= 0 ? sweep[k].second : fast.exact_ratio, m, *std::min_element(sweep_recalls[k].begin(), sweep_recalls[k].end()),
                  Percentile(sweep_seconds[k], 0.5), Percentile(sweep_seconds[k], 0.95));
    }
  }
  if (new_files.empty()) {
    std::printf("true style: top 1 %d of %d (%.3f), top 20 %d (%.3f); kept by pruning %d\n", top1, ranked_queries, double(top1) / std::max(1, ranked_queries), top20, double(top20) / std::max(1, ranked_queries), pruned_true);
    if (compared > 0) std::printf("exhaustive: top 1 %d of %d, top 20 %d\n", exhaustive_top1, compared, exhaustive_top20);
  } else if (compared > 0) {
    std::printf("new styles: the fast path's top 1 is the exhaustive top 1 in %d of %d\n", new_top1_agree, compared);
  }
  std::printf("peak resident memory %.0f MB\n", PeakMegabytes());
  return 0;
}
