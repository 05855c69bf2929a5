#include "retrieval/retrieve.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "base/errors.h"
#include "formats/example_model.h"
#include "formats/strand_formats.h"
#include "index/style_record.h"
#include "indexer/index_build.h"
#include "retrieval/query_maker.h"
#include "retrieval/retrieve_2d.h"
#include "retrieval/strand_distance.h"
#include "retrieval/video_retrieval.h"
#include "synth/synth.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

// Eq. 1 by brute force, each point capped at `cap`.
double BruteForceDistance(const OrientedPoints& query, const OrientedPoints& style, double cap) {
  double sum = 0;
  for (std::size_t i = 0; i < query.size(); ++i) {
    const float* p = &query.positions[3 * i];
    const float* t = &query.tangents[3 * i];
    double best = cap;
    for (std::size_t j = 0; j < style.size(); ++j) {
      const float* u = &style.tangents[3 * j];
      if (t[0] * u[0] + t[1] * u[1] + t[2] * u[2] <= 0) continue;
      const float* q = &style.positions[3 * j];
      best = std::min(best, std::sqrt(double((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]))));
    }
    sum += best;
  }
  return sum;
}

TEST(StrandDistance, EqualsBruteForceWithTangentFlipsAndGivesUpOnlyAboveTheBound) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    // Extents up to 1.5 m so that some points are beyond the 1 m cap.
    const float extent = seed == 6 ? 1.5f : 0.1f;
    const OrientedPoints style = RandomOrientedPoints(seed == 5 ? 3 : 800, seed, extent);
    OrientedPoints query = RandomOrientedPoints(150, seed + 50, extent);
    // Flip a third of the query tangents.
    for (std::size_t i = 0; i < query.size(); i += 3) {
      for (int k = 0; k < 3; ++k) query.tangents[3 * i + k] = -query.tangents[3 * i + k];
    }
    const OrientedPointKdTree tree(style);
    // The same samples in stored k-d tree order, as the index holds them.
    const auto order = OrderForStoredKdTree(style);
    OrientedPoints ordered;
    ordered.positions = PermuteRows(style.positions, order, 3);
    ordered.tangents = PermuteRows(style.tangents, order, 3);
    const StoredKdTree stored(ordered);
    for (double cap : {1.0, 0.05, 0.01}) {
      const double expected = BruteForceDistance(query, style, cap);
      EXPECT_NEAR(StrandDistance(query, tree, cap), expected, 1e-9 * query.size()) << "seed " << seed << " cap " << cap;
      EXPECT_NEAR(StrandDistance(query, stored, cap), expected, 1e-9 * query.size()) << "seed " << seed << " cap " << cap;
      EXPECT_TRUE(std::isinf(StrandDistance(query, stored, cap, expected * 0.999)));
      EXPECT_NEAR(StrandDistance(query, tree, cap, expected * 1.001), expected, 1e-9 * query.size());
      EXPECT_TRUE(std::isinf(StrandDistance(query, tree, cap, expected * 0.999)));
    }
  }
}

class Retrieval : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("hair_retrieval_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    SynthOptions synth;
    synth.count = 16;  // Two of each of the eight categories.
    synth.strands = 600;
    synth.vertices = 20;
    synth.output = root_ / "db";
    SynthesizeDatabase(synth);
    IndexBuildOptions build;
    build.database = root_ / "db";
    build.output = root_ / "index";
    build.styles_per_shard = 5;
    BuildIndex(build);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static MadeQuery QueryFromStyle(const HairIndex& index, std::size_t i, std::uint64_t seed) {
    const HairModel style = ReadHairModel(root_ / "db" / index.style(i).source_path);
    QueryMakerOptions options;
    options.seed = seed;
    return MakeVideoLikeQuery(style, index.ReadRoughMesh(i), options);
  }
  static inline fs::path root_;
};

// Two styles of each category: the two buzz cuts differ little where a front-facing video sees
// them, so one miss in 16 is allowed; every true style must be in the top 3.
TEST_F(Retrieval, AQueryMadeFromStyleIRanksStyleIFirstAndPruningKeepsIt) {
  const HairIndex index(root_ / "index");
  ASSERT_EQ(index.size(), 16u);
  RetrievalOptions options;
  options.top_k = 5;
  int first = 0;
  for (std::size_t i = 0; i < index.size(); ++i) {
    const MadeQuery made = QueryFromStyle(index, i, 1 + i);
    EXPECT_GE(made.fragments.num_strands(), 30u) << "style " << i;
    ASSERT_GT(made.query.strands.size(), 200u);
    ASSERT_TRUE(made.query.hull && made.query.hull->num_faces() > 100);
    const std::vector<std::size_t> kept = PruneByShape(index, made.query, options);
    EXPECT_NE(std::find(kept.begin(), kept.end(), i), kept.end()) << "pruning dropped the true style " << i;
    if (std::find(kept.begin(), kept.end(), i) == kept.end()) continue;
    const RetrievalResult result = Retrieve(index, made.query, options);
    ASSERT_FALSE(result.ranked.empty());
    if (result.ranked[0].index == i) {
      ++first;
    } else {
      std::printf("style %zu: ranked %zu first (%.2f mm against %.2f)\n", i, result.ranked[0].index, 1000 * result.ranked[0].mean_distance,
                  1000 * std::find_if(result.ranked.begin(), result.ranked.end(), [&](const RankedStyle& r) { return r.index == i; })->mean_distance);
    }
    const auto rank = std::find_if(result.ranked.begin(), result.ranked.end(), [&](const RankedStyle& r) { return r.index == i; }) - result.ranked.begin();
    EXPECT_LT(rank, 3) << "style " << i;
    for (std::size_t r = 1; r < result.ranked.size(); ++r) EXPECT_LE(result.ranked[r - 1].distance, result.ranked[r].distance);
  }
  EXPECT_GE(first, 15);
}

TEST_F(Retrieval, WithoutTheHullTheStrandsWidthPrunesAndKeepsTheTrueStyleInTheTop5) {
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  options.top_k = 5;
  for (std::size_t i = 0; i < index.size(); i += 3) {
    MadeQuery made = QueryFromStyle(index, i, 100 + i);
    made.query.hull.reset();
    const std::vector<std::size_t> kept = PruneByShape(index, made.query, options);
    EXPECT_NE(std::find(kept.begin(), kept.end(), i), kept.end()) << "pruning dropped the true style " << i;
    const RetrievalResult result = Retrieve(index, made.query, options);
    ASSERT_FALSE(result.ranked.empty());
    EXPECT_NE(std::find_if(result.ranked.begin(), result.ranked.end(), [&](const RankedStyle& r) { return r.index == i; }), result.ranked.end()) << "style " << i;
    EXPECT_LT(result.candidates, index.size()) << "the strands' width pruned nothing";
  }
}

// A head frame a centimetre off: the translation found brings the query back onto its style, and
// with it the true style ranks first again.
TEST_F(Retrieval, MovingTheQueryOntoEachCandidateUndoesAnOffsetHeadFrame) {
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  options.top_k = 5;
  const std::array<float, 3> offset{0.008f, -0.006f, 0.005f};
  int first_without = 0, first_with = 0;
  double residual = 0;
  for (std::size_t i = 0; i < index.size(); i += 2) {
    MadeQuery made = QueryFromStyle(index, i, 300 + i);
    made.query.strands = Translated(made.query.strands, offset);
    made.query.hull.reset();
    const StoredKdTree tree(index.ReadSamples(i));
    const std::array<float, 3> shift = AlignQueryTranslation(made.query.strands, tree, 6, 0.02, 0.03);
    residual += std::hypot(shift[0] + offset[0], shift[1] + offset[1], shift[2] + offset[2]);
    EXPECT_LT(StrandDistance(Translated(made.query.strands, shift), tree, options.point_cap), StrandDistance(made.query.strands, tree, options.point_cap));
    first_without += Retrieve(index, made.query, options).ranked.at(0).index == i;
    options.align_rounds = 6;
    first_with += Retrieve(index, made.query, options).ranked.at(0).index == i;
    options.align_rounds = 0;
  }
  // Measured: the offset's 11 mm falls to 3 mm on average (the match slides along the strands,
  // so one axis can stay off); the true style first in 5 of 8 against 4 of 8: the freedom to move
  // lets other styles fit better too.
  const double offset_norm = std::hypot(offset[0], offset[1], offset[2]);
  std::printf("true style first: %d of 8 with the offset, %d of 8 moved back; residual offset %.1f mm of %.1f\n", first_without, first_with,
              1000 * residual / 8, 1000 * offset_norm);
  EXPECT_LT(residual / 8, 0.5 * offset_norm);
  EXPECT_GE(first_with, first_without);
  // A shift limit holds.
  const MadeQuery made = QueryFromStyle(index, 0, 1);
  const std::array<float, 3> far = AlignQueryTranslation(Translated(made.query.strands, {0.05f, 0, 0}), StoredKdTree(index.ReadSamples(0)), 6, 0.08, 0.01);
  EXPECT_LE(std::hypot(far[0], far[1], far[2]), 0.01 + 1e-6);
}

// X_h cut off below (long hair leaving the frame): a style taller than X_h is kept only when the
// query says so.
TEST_F(Retrieval, AHullCutOffBelowBoundsTheHeightOnlyFromBelow) {
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  int kept_plain = 0, kept_cut = 0;
  for (std::size_t i = 0; i < index.size(); ++i) {
    MadeQuery made = QueryFromStyle(index, i, 500 + i);
    // Keep X_h's upper 60%.
    const std::array<float, 6> box = MeshBounds(*made.query.hull);
    const float cut = box[4] - 0.6f * (box[4] - box[1]);
    TriangleMesh upper;
    std::vector<std::int64_t> remap(made.query.hull->num_vertices(), -1);
    for (std::size_t f = 0; f < made.query.hull->num_faces(); ++f) {
      const std::uint32_t* t = &made.query.hull->faces[3 * f];
      bool keep = true;
      for (int k = 0; k < 3; ++k) keep = keep && made.query.hull->vertices[3 * t[k] + 1] >= cut;
      if (!keep) continue;
      for (int k = 0; k < 3; ++k) {
        if (remap[t[k]] < 0) {
          remap[t[k]] = std::int64_t(upper.num_vertices());
          for (int c = 0; c < 3; ++c) upper.vertices.push_back(made.query.hull->vertices[3 * t[k] + std::size_t(c)]);
        }
        upper.faces.push_back(std::uint32_t(remap[t[k]]));
      }
    }
    made.query.hull = upper;
    auto kept = PruneByShape(index, made.query, options);
    kept_plain += std::find(kept.begin(), kept.end(), i) != kept.end();
    made.query.hull_cut_below = true;
    kept = PruneByShape(index, made.query, options);
    kept_cut += std::find(kept.begin(), kept.end(), i) != kept.end();
  }
  // Measured: 0 and 15 of 16 (the one left out is also narrower than its cut X_h's bounds allow).
  EXPECT_LE(kept_plain, 2);
  EXPECT_GE(kept_cut, 14);
}

// Query strands lifted to a wrong depth lie centimetres off the hair. Each such point adds the
// cap to every style but the fullest, which has hair within reach of more of them: with a cap of
// a few centimetres those points decide the ranking, with a tighter one the points on the hair do.
TEST_F(Retrieval, ATighterPointCapKeepsQueryPointsOffTheHairFromChoosingTheStyle) {
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  options.prune = false;
  options.top_k = 16;
  const std::array<double, 3> centre = QueryMakerOptions().centre;  // The head centre the queries are made around.
  int first_loose = 0, first_tight = 0, rank_loose = 0, rank_tight = 0;
  for (std::size_t i = 0; i < index.size(); ++i) {
    MadeQuery made = QueryFromStyle(index, i, 700 + i);
    HairModel& fragments = made.fragments;
    // Every third fragment 2 to 4 cm out from the head centre (its depth wrong).
    for (std::size_t f = 0; f < fragments.num_strands(); f += 3) {
      const double out = 0.02 + 0.02 * double(f % 7) / 6;
      for (std::uint32_t p = fragments.strand_offsets[f]; p < fragments.strand_offsets[f + 1]; ++p) {
        double d[3], norm = 0;
        for (int k = 0; k < 3; ++k) {
          d[k] = fragments.points[3 * p + std::size_t(k)] - centre[std::size_t(k)];
          norm += d[k] * d[k];
        }
        norm = std::sqrt(norm);
        for (int k = 0; k < 3; ++k) fragments.points[3 * p + std::size_t(k)] += float(out * d[k] / norm);
      }
    }
    made.query.strands = SampleStrandsByArcLength(fragments, index.sample_spacing());
    const auto rank_of = [&](double cap) {
      options.point_cap = cap;
      const RetrievalResult result = Retrieve(index, made.query, options);
      return int(std::find_if(result.ranked.begin(), result.ranked.end(), [&](const RankedStyle& r) { return r.index == i; }) - result.ranked.begin()) + 1;
    };
    const int loose = rank_of(0.05), tight = rank_of(0.02);
    first_loose += loose == 1;
    first_tight += tight == 1;
    rank_loose += loose;
    rank_tight += tight;
  }
  std::printf("true style first: %d of 16 with a 5 cm cap, %d with 2 cm; mean rank %.2f and %.2f\n", first_loose, first_tight, rank_loose / 16.0,
              rank_tight / 16.0);
  EXPECT_GT(first_tight, first_loose);
  EXPECT_LT(rank_tight, rank_loose);
}

// X_h 1.3 times too large, as where the head frame's scale is that far off (COLMAP's focal length
// on a short video, benchmarks/RESULTS.md): the paper's pruning, widened as far as the video policy
// widens it, drops the true style, and ranking every style does not.
TEST_F(Retrieval, RankingEveryStyleKeepsTheTrueStyleWhereXhIsOffTheHairsSize) {
  const HairIndex index(root_ / "index");
  VideoRetrievalOptions pruned;  // The defaults: pruned, as the paper.
  pruned.retrieval.top_k = 5;
  VideoRetrievalOptions unpruned = pruned;
  unpruned.rank_every_style_up_to = 1000;
  int kept_pruned = 0, kept_unpruned = 0;
  for (std::size_t i = 0; i < index.size(); ++i) {
    MadeQuery made = QueryFromStyle(index, i, 900 + i);
    TriangleMesh large = *made.query.hull;
    const std::array<float, 6> box = MeshBounds(large);
    for (std::size_t v = 0; v < large.num_vertices(); ++v)
      for (int k = 0; k < 3; ++k) {
        const float middle = 0.5f * (box[k] + box[3 + k]);
        large.vertices[3 * v + k] = middle + 1.3f * (large.vertices[3 * v + k] - middle);
      }
    const auto in_top = [&](const VideoRetrievalOptions& options) {
      const VideoRetrievalResult result = RetrieveForVideo(index, made.fragments, large, false, options);
      const bool prunes = options.rank_every_style_up_to < index.size();
      EXPECT_EQ(result.pruned, prunes);
      if (!prunes) {
        EXPECT_EQ(result.retrieval.candidates, index.size());
      }
      return std::any_of(result.retrieval.ranked.begin(), result.retrieval.ranked.end(), [&](const RankedStyle& r) { return r.index == i; });
    };
    kept_pruned += in_top(pruned);
    kept_unpruned += in_top(unpruned);
  }
  // Measured: 9 and 16 of 16 (15 with a 5 cm cap).
  std::printf("true style in the top 5 with X_h 1.3 times too large: %d of 16 pruned, %d unpruned\n", kept_pruned, kept_unpruned);
  EXPECT_GE(kept_unpruned, 15);
  EXPECT_LT(kept_pruned, kept_unpruned);
}

TEST_F(Retrieval, RankingIsExactAndTheSameOnOneThreadOrMany) {
  const HairIndex index(root_ / "index");
  const MadeQuery made = QueryFromStyle(index, 3, 7);
  RetrievalOptions options;
  options.prune = false;
  options.top_k = 16;
  options.jobs = 1;
  const RetrievalResult one = Retrieve(index, made.query, options);
  options.jobs = 4;
  const RetrievalResult many = Retrieve(index, made.query, options);
  ASSERT_EQ(one.ranked.size(), 16u);
  ASSERT_EQ(many.ranked.size(), 16u);
  for (std::size_t r = 0; r < 16; ++r) {
    EXPECT_EQ(one.ranked[r].index, many.ranked[r].index);
    EXPECT_EQ(one.ranked[r].distance, many.ranked[r].distance);
    // Against Eq. 1 by brute force over the stored samples.
    EXPECT_NEAR(one.ranked[r].distance, BruteForceDistance(made.query.strands, index.ReadSamples(one.ranked[r].index), options.point_cap), 1e-6);
  }
  // With a smaller K, candidates are abandoned early, and the top K is the same.
  options.top_k = 3;
  const RetrievalResult top3 = Retrieve(index, made.query, options);
  ASSERT_EQ(top3.ranked.size(), 3u);
  for (std::size_t r = 0; r < 3; ++r) EXPECT_EQ(top3.ranked[r].index, one.ranked[r].index);
}

TEST_F(Retrieval, TwoDRetrievalSeesTheSameCandidatesAndRanksTheTrueStyleHigh) {
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  Retrieval2DOptions options_2d;
  options_2d.top_k = 5;
  int first = 0, top3 = 0;
  for (std::size_t i = 0; i < index.size(); i += 2) {
    const MadeQuery made = QueryFromStyle(index, i, 1 + i);
    const std::vector<std::size_t> kept = PruneByShape(index, made.query, options);
    const Retrieval2DResult result = Retrieve2D(index, made.query.strands, kept, options_2d);
    ASSERT_FALSE(result.ranked.empty());
    EXPECT_EQ(result.candidates, kept.size());
    for (std::size_t r = 1; r < result.ranked.size(); ++r) EXPECT_LE(result.ranked[r - 1].distance, result.ranked[r].distance);
    const auto rank = std::find_if(result.ranked.begin(), result.ranked.end(), [&](const RankedStyle& r) { return r.index == i; }) - result.ranked.begin();
    first += rank == 0;
    top3 += rank < 3;
  }
  // Measured: 2D ranks the true style first less often than 3D does (benchmarks/RESULTS.md).
  EXPECT_GE(top3, 6) << "of 8";
  EXPECT_GE(first, 4) << "of 8";
}

TEST(ProjectIntoViews, TheHeadAndHairInFrontHidePoints) {
  Retrieval2DOptions options;
  options.azimuths = {0, 90, 180};
  OrientedPoints points;
  // In front of the face, pointing down; behind the head; and 5 cm behind the first (hidden by
  // it from the front only when self-occluded).
  points.positions = {0.0f, 1.72f, 0.15f, 0.0f, 1.72f, -0.15f, 0.0f, 1.72f, 0.10f};
  points.tangents = {0, -1, 0, 0, -1, 0, 0, -1, 0};
  const auto seen = ProjectIntoViews(points, options, /*self_occlusion=*/true);
  ASSERT_EQ(seen.size(), 3u);
  // From the front: the first point only, at the image centre, its tangent down.
  ASSERT_EQ(seen[0].size(), 1u);
  EXPECT_NEAR(seen[0].positions[0], 0.0f, 1e-6f);
  EXPECT_NEAR(seen[0].positions[1], 0.0f, 1e-6f);
  EXPECT_NEAR(seen[0].tangents[1], -1.0f, 1e-6f);
  // From the side (+x) the three lie beside the head's outline, in different pixels: all seen.
  EXPECT_EQ(seen[1].size(), 3u);
  // From behind: the back point only (the others are behind the head).
  ASSERT_EQ(seen[2].size(), 1u);
  EXPECT_EQ(ProjectIntoViews(points, options, /*self_occlusion=*/false)[0].size(), 2u);
  // A tangent along the view ray is not traced.
  points.tangents = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  EXPECT_EQ(ProjectIntoViews(points, options, false)[0].size(), 0u);
}

TEST(StrandDistance2D, EqualsBruteForceSummedOverTheFrames) {
  std::vector<ProjectedView> query, style;
  double expected = 0;
  for (std::uint64_t v = 0; v < 3; ++v) {
    OrientedPoints q = RandomOrientedPoints(80, 10 + v, 0.1f), s = RandomOrientedPoints(v == 2 ? 0 : 300, 20 + v, 0.1f);
    for (OrientedPoints* points : {&q, &s}) {
      // Into the plane z = 0 with unit 2D tangents.
      for (std::size_t i = 0; i < points->size(); ++i) {
        points->positions[3 * i + 2] = 0;
        float* t = &points->tangents[3 * i];
        t[2] = 0;
        const float n = std::sqrt(t[0] * t[0] + t[1] * t[1]);
        t[0] = n > 0 ? t[0] / n : 1.0f, t[1] = n > 0 ? t[1] / n : 0.0f;
      }
    }
    expected += BruteForceDistance(q, s, 0.05);
    query.push_back(q);
    style.push_back(s);
  }
  EXPECT_NEAR(StrandDistance2D(query, style, 0.05), expected, 1e-6);
  EXPECT_TRUE(std::isinf(StrandDistance2D(query, style, 0.05, expected * 0.999)));
  style.pop_back();
  EXPECT_THROW(StrandDistance2D(query, style, 0.05), ValueError);
}

TEST(CoarseStrandDistance, EqualsEq1ByBruteForce) {
  const OrientedPoints coarse = RandomOrientedPoints(300, 3, 0.1f);
  OrientedPoints query = RandomOrientedPoints(60, 4, 0.12f);
  for (std::size_t i = 0; i < query.size(); i += 4) {
    for (int k = 0; k < 3; ++k) query.tangents[3 * i + k] = -query.tangents[3 * i + k];
  }
  for (double cap : {0.05, 1.0}) EXPECT_NEAR(CoarseStrandDistance(query, coarse, cap), BruteForceDistance(query, coarse, cap), 1e-5);
}

TEST_F(Retrieval, TheFastPathFindsWhatTheExhaustiveOneFinds) {
  const HairIndex index(root_ / "index");
  RetrievalOptions exhaustive;
  exhaustive.exhaustive = true;
  exhaustive.prune = false;
  exhaustive.top_k = 3;
  RetrievalOptions fast = exhaustive;
  fast.exhaustive = false;
  fast.exact_candidates = 6;  // Of 16.
  fast.exact_ratio = 0;       // A fixed count.
  int same_top3 = 0;
  for (std::size_t i = 0; i < index.size(); ++i) {
    const MadeQuery made = QueryFromStyle(index, i, 200 + i);
    const RetrievalResult a = Retrieve(index, made.query, exhaustive);
    const RetrievalResult b = Retrieve(index, made.query, fast);
    EXPECT_EQ(b.exact, 6u);
    ASSERT_EQ(a.ranked.size(), 3u);
    ASSERT_EQ(b.ranked.size(), 3u);
    EXPECT_EQ(a.ranked[0].index, b.ranked[0].index) << "style " << i;
    bool same = true;
    for (int r = 0; r < 3; ++r) same = same && a.ranked[r].index == b.ranked[r].index && a.ranked[r].distance == b.ranked[r].distance;
    same_top3 += same;
  }
  // A regression guard (measured: 12 of 16 with 6 of 16 candidates exact); recall at scale is in
  // benchmarks/RESULTS.md.
  EXPECT_GE(same_top3, 12) << "of 16";
  // With as many exact candidates as candidates, the fast path is the exhaustive one.
  fast.exact_candidates = 16;
  const MadeQuery made = QueryFromStyle(index, 5, 9);
  const RetrievalResult a = Retrieve(index, made.query, exhaustive), b = Retrieve(index, made.query, fast);
  for (int r = 0; r < 3; ++r) EXPECT_EQ(a.ranked[r].index, b.ranked[r].index);
}

TEST_F(Retrieval, WithARatioEveryCandidateNearTheKthFastScoreIsRankedExactly) {
  const HairIndex index(root_ / "index");
  RetrievalOptions fast;
  fast.prune = false;
  fast.top_k = 3;
  fast.exact_candidates = 2;
  fast.exact_ratio = 1.3;
  for (std::size_t i = 0; i < index.size(); i += 5) {
    const MadeQuery made = QueryFromStyle(index, i, 300 + i);
    // The fast stage's scores, as Retrieve computes them.
    const OrientedPoints few = CoarseSamples(made.query.strands, fast.fast_query_points);
    std::vector<double> scores;
    for (std::size_t j = 0; j < index.size(); ++j) scores.push_back(CoarseStrandDistance(few, index.CoarseSamples(j), fast.point_cap, CoarseSpread(index, j, fast.coarse_spread)));
    std::vector<double> sorted = scores;
    std::sort(sorted.begin(), sorted.end());
    const auto within = std::size_t(std::count_if(scores.begin(), scores.end(), [&](double v) { return v <= 1.3 * sorted[2]; }));
    const RetrievalResult r = Retrieve(index, made.query, fast);
    EXPECT_EQ(r.exact, std::max<std::size_t>(2, within)) << "style " << i;
    EXPECT_GE(r.exact, 3u);
  }
}

TEST_F(Retrieval, BadInputsAreRejected) {
  EXPECT_THROW(HairIndex(root_ / "absent"), IoError);
  const HairIndex index(root_ / "index");
  RetrievalOptions options;
  EXPECT_THROW(Retrieve(index, RetrievalQuery{}, options), ValueError);
  options.top_k = 0;
  EXPECT_THROW(options.Check(), ValueError);
}

}  // namespace
}  // namespace hair
