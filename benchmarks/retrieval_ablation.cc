// The paper's "3D vs. 2D" ablation (issue 5, benchmark c), printed for benchmarks/RESULTS.md: the
// same video-like queries ranked by 3D retrieval (Eq. 1 on the query strands) and by 2D retrieval
// (candidates projected into the frames, Eq. 1 in 2D against the projected query strands).
//
// Usage:
//   retrieval_ablation INDEX [--queries N]
//     queries made from INDEX's own styles: the true style's top-1 and top-20 rates and the cost
//     of each method (INDEX's database folder must hold the style files);
//   retrieval_ablation --variants DB --styles N --work DIR
//     the frontal bias: from the first N styles of DB, a database of each style, a "side" variant
//     (strands rooted at the sides, 50 to 130 degrees of azimuth, turned 4 degrees about the
//     vertical axis) and a "front" variant (strands rooted within 45 degrees of the face's
//     direction, turned the same), indexed into DIR; a query from each style, and how often each
//     method ranks the style above its side variant and above its front variant.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "base/allocator_tuning.h"
#include "benchmarks/measure_support.h"
#include "formats/strand_formats.h"
#include "index/hair_index.h"
#include "index/stored_kdtree.h"
#include "indexer/index_build.h"
#include "retrieval/query_maker.h"
#include "retrieval/retrieve.h"
#include "retrieval/retrieve_2d.h"
#include "retrieval/strand_distance.h"

namespace {

using namespace hair;
namespace fs = std::filesystem;

long RankOf(const std::vector<RankedStyle>& ranked, std::size_t i) {
  const auto it = std::find_if(ranked.begin(), ranked.end(), [&](const RankedStyle& s) { return s.index == i; });
  return it == ranked.end() ? -1 : long(it - ranked.begin());
}

// Strands whose root azimuth (degrees from the face's direction) is within [low, high] in absolute
// value, turned by `degrees` about the vertical axis through the head centre: they move along the
// azimuth, which a view from the front sees for strands at the front and hardly for those at the
// sides (there the motion is along the view ray). Strand and point counts stay the same.
HairModel TurnStrands(const HairModel& model, double low, double high, double degrees) {
  const std::array<double, 3> centre = QueryMakerOptions().centre;
  const double c = std::cos(degrees * M_PI / 180.0), s = std::sin(degrees * M_PI / 180.0);
  HairModel out = model;
  out.colors.clear(), out.thickness.clear(), out.transparency.clear();
  for (std::size_t k = 0; k < model.num_strands(); ++k) {
    const std::uint32_t begin = model.strand_begin(k), end = model.strand_offsets[k + 1];
    const float* root = model.point(begin);
    const double azimuth = std::abs(std::atan2(root[0] - centre[0], root[2] - centre[2]) * 180.0 / M_PI);
    if (azimuth < low || azimuth > high) continue;
    for (std::uint32_t v = begin; v < end; ++v) {
      float* p = &out.points[3 * std::size_t(v)];
      const double x = p[0] - centre[0], z = p[2] - centre[2];
      p[0] = float(centre[0] + c * x + s * z);
      p[2] = float(centre[2] - s * x + c * z);
    }
  }
  return out;
}

MadeQuery QueryFrom(const HairModel& style, const TriangleMesh& rough, double spacing, std::uint64_t seed) {
  QueryMakerOptions maker;
  maker.seed = seed;
  maker.sample_spacing = spacing;
  return MakeVideoLikeQuery(style, rough, maker);
}

int RunOnIndex(const fs::path& index_path, int queries) {
  const HairIndex index(index_path);
  RetrievalOptions fast, exhaustive;
  exhaustive.exhaustive = true;
  const Retrieval2DOptions options_2d;
  std::vector<double> seconds_fast, seconds_exhaustive, seconds_2d, points_3d, points_2d;
  int top1_3d = 0, top20_3d = 0, top1_2d = 0, top20_2d = 0, used = 0;
  for (int q = 0; q < queries; ++q) {
    const std::size_t truth = std::size_t((double(q) + 0.5) * double(index.size()) / queries);
    const HairModel style = ReadHairModel(fs::path(index.database()) / index.style(truth).source_path);
    const MadeQuery made = QueryFrom(style, index.ReadRoughMesh(truth), index.sample_spacing(), 2000 + std::uint64_t(q));
    if (made.query.strands.size() == 0) continue;
    ++used;
    const RetrievalResult a = Retrieve(index, made.query, fast);
    const RetrievalResult b = Retrieve(index, made.query, exhaustive);
    const Retrieval2DResult c = Retrieve2D(index, made.query.strands, PruneByShape(index, made.query, fast), options_2d);
    seconds_fast.push_back(a.seconds_total);
    seconds_exhaustive.push_back(b.seconds_total);
    seconds_2d.push_back(c.seconds_total);
    points_3d.push_back(double(b.query_points));
    points_2d.push_back(double(c.query_points));
    const long r3 = RankOf(b.ranked, truth), r2 = RankOf(c.ranked, truth);
    top1_3d += r3 == 0, top20_3d += r3 >= 0 && r3 < 20, top1_2d += r2 == 0, top20_2d += r2 >= 0 && r2 < 20;
    std::fprintf(stderr, "query %d (style %zu): 3D rank %ld, 2D rank %ld\n", q, truth, r3, r2);
  }
  std::printf("# retrieval_ablation (3D vs. 2D)\n\nindex %s: %zu styles; %d queries made from its styles (%d with visible strands); %zu frames for 2D\n\n", index_path.c_str(), index.size(),
              queries, used, options_2d.azimuths.size());
  std::printf("| method | true style top 1 | top 20 | p50 s | p95 s | query points p50 |\n|---|---|---|---|---|---|\n");
  std::printf("| 3D, exhaustive exact | %d of %d | %d | %.3f | %.3f | %.0f |\n", top1_3d, used, top20_3d, Percentile(seconds_exhaustive, 0.5), Percentile(seconds_exhaustive, 0.95),
              Percentile(points_3d, 0.5));
  std::printf("| 3D, fast path | - | - | %.3f | %.3f | %.0f |\n", Percentile(seconds_fast, 0.5), Percentile(seconds_fast, 0.95), Percentile(points_3d, 0.5));
  std::printf("| 2D, exhaustive exact | %d of %d | %d | %.3f | %.3f | %.0f |\n", top1_2d, used, top20_2d, Percentile(seconds_2d, 0.5), Percentile(seconds_2d, 0.95), Percentile(points_2d, 0.5));
  return 0;
}

// About 7 mm at the side of a 10 cm head: above the queries' 1 to 3 mm of noise.
constexpr double kTurnDegrees = 4;

int RunVariants(const fs::path& database, int styles, const fs::path& work) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(database / "styles")) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  files.resize(std::min(files.size(), std::size_t(styles)));
  fs::remove_all(work);
  fs::create_directories(work / "db");
  const char* kinds[3] = {"base", "side", "front"};
  for (std::size_t i = 0; i < files.size(); ++i) {
    const HairModel base = ReadHairModel(files[i]);
    const HairModel variants[3] = {base, TurnStrands(base, 50, 130, kTurnDegrees), TurnStrands(base, 0, 45, kTurnDegrees)};
    for (int k = 0; k < 3; ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "style-%05zu-%s.hair", i, kinds[k]);
      WriteHairModel(variants[k], work / "db" / name, StrandFormat::kCemYukselHair);
    }
  }
  IndexBuildOptions build;
  build.database = work / "db";
  build.output = work / "index";
  BuildIndex(build);
  const HairIndex index(work / "index");
  // Index positions of each style's three files (the index sorts by path: base, front, side).
  auto find = [&](std::size_t i, const char* kind) {
    char name[64];
    std::snprintf(name, sizeof name, "style-%05zu-%s.hair", i, kind);
    for (std::size_t j = 0; j < index.size(); ++j) {
      if (fs::path(index.style(j).source_path).filename() == name) return j;
    }
    throw std::runtime_error(std::string("not indexed: ") + name);
  };
  RetrievalOptions options;
  options.exhaustive = true;
  const Retrieval2DOptions options_2d;
  int used = 0, side_3d = 0, front_3d = 0, side_2d = 0, front_2d = 0, top1_3d = 0, top1_2d = 0;
  double margin_side_3d = 0, margin_front_3d = 0, margin_side_2d = 0, margin_front_2d = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::size_t base = find(i, "base"), side = find(i, "side"), front = find(i, "front");
    const HairModel style = ReadHairModel(work / "db" / index.style(base).source_path);
    const MadeQuery made = QueryFrom(style, index.ReadRoughMesh(base), index.sample_spacing(), 3000 + i);
    if (made.query.strands.size() == 0) continue;
    ++used;
    const std::vector<ProjectedView> query_2d = ProjectIntoViews(made.query.strands, options_2d, false);
    double d3[3], d2[3];
    const std::size_t which[3] = {base, side, front};
    for (int k = 0; k < 3; ++k) {
      const OrientedPoints samples = index.ReadSamples(which[k]);
      d3[k] = StrandDistance(made.query.strands, StoredKdTree(samples), options.point_cap);
      d2[k] = StrandDistance2D(query_2d, ProjectIntoViews(samples, options_2d, true), options_2d.point_cap);
    }
    side_3d += d3[0] < d3[1], front_3d += d3[0] < d3[2], side_2d += d2[0] < d2[1], front_2d += d2[0] < d2[2];
    // How much farther the variant is than the style itself, relative to the style's distance.
    margin_side_3d += (d3[1] - d3[0]) / d3[0], margin_front_3d += (d3[2] - d3[0]) / d3[0];
    margin_side_2d += (d2[1] - d2[0]) / d2[0], margin_front_2d += (d2[2] - d2[0]) / d2[0];
    top1_3d += RankOf(Retrieve(index, made.query, options).ranked, base) == 0;
    top1_2d += RankOf(Retrieve2D(index, made.query.strands, PruneByShape(index, made.query, options), options_2d).ranked, base) == 0;
    std::fprintf(stderr, "style %zu: 3D %.4f side %.4f front %.4f; 2D %.4f side %.4f front %.4f\n", i, d3[0], d3[1], d3[2], d2[0], d2[1], d2[2]);
  }
  std::printf("# retrieval_ablation --variants (frontal bias)\n\n%zu styles of %s, each with a side and a front variant (%zu styles indexed); %d queries\n\n", files.size(), database.c_str(),
              index.size(), used);
  std::printf("| method | style above its side variant | above its front variant | mean margin, side | mean margin, front | top 1 of all |\n|---|---|---|---|---|---|\n");
  std::printf("| 3D | %d of %d | %d | %.3f | %.3f | %d |\n", side_3d, used, front_3d, margin_side_3d / used, margin_front_3d / used, top1_3d);
  std::printf("| 2D | %d of %d | %d | %.3f | %.3f | %d |\n", side_2d, used, front_2d, margin_side_2d / used, margin_front_2d / used, top1_2d);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  try {
    if (argc >= 2 && std::strcmp(argv[1], "--variants") == 0) {
      fs::path database, work;
      int styles = 60;
      database = argc > 2 ? argv[2] : "";
      for (int i = 3; i < argc; ++i) {
        if (std::strcmp(argv[i], "--styles") == 0 && i + 1 < argc) styles = std::atoi(argv[++i]);
        else if (std::strcmp(argv[i], "--work") == 0 && i + 1 < argc) work = argv[++i];
      }
      if (database.empty() || work.empty()) throw std::runtime_error("--variants needs a database and --work DIR");
      return RunVariants(database, styles, work);
    }
    if (argc < 2) throw std::runtime_error("usage: retrieval_ablation INDEX [--queries N] | --variants DB --styles N --work DIR");
    int queries = 40;
    for (int i = 2; i < argc; ++i) {
      if (std::strcmp(argv[i], "--queries") == 0 && i + 1 < argc) queries = std::atoi(argv[++i]);
    }
    return RunOnIndex(argv[1], queries);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retrieval_ablation: %s\n", e.what());
    return 1;
  }
}
