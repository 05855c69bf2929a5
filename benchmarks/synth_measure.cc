// Measurements of the procedural head and database (issue 3), printed for benchmarks/RESULTS.md:
//   head: bounding box against the USC head and the mean surface distance after alignment;
//   speed: styles per second on one core at 10,000 x 100 and at the demo's size;
//   bytes per style; vertices inside the head;
//   diversity: the paper's Eq. 1 (mean per point, symmetrised) between 200 styles.
// Usage: synth_measure [--quick]   (reads ../shared/data when present)
#include <openvdb/openvdb.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "base/allocator_tuning.h"
#include "base/timer.h"
#include "benchmarks/measure_support.h"
#include "formats/example_model.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "retrieval/oriented_point_grid.h"
#include "synth/hairstyle_generator.h"
#include "synth/procedural_head.h"

namespace {

using namespace hair;
// Area-uniform samples on a mesh.
std::vector<openvdb::Vec3d> SampleSurface(const TriangleMesh& m, int count, std::uint64_t seed) {
  std::vector<double> cumulative;
  double total = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    TriangleMesh one;
    for (int k = 0; k < 3; ++k) one.vertices.insert(one.vertices.end(), &m.vertices[3 * m.faces[3 * f + k]], &m.vertices[3 * m.faces[3 * f + k]] + 3);
    one.faces = {0, 1, 2};
    total += SurfaceArea(one);
    cumulative.push_back(total);
  }
  SplitMix64 random(seed);
  std::vector<openvdb::Vec3d> samples;
  for (int i = 0; i < count; ++i) {
    const std::size_t f = std::min<std::size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), random.Uniform() * total) - cumulative.begin(), m.num_faces() - 1);
    double s = random.Uniform(), t = random.Uniform();
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const float* a = &m.vertices[3 * m.faces[3 * f]];
    const float* b = &m.vertices[3 * m.faces[3 * f + 1]];
    const float* c = &m.vertices[3 * m.faces[3 * f + 2]];
    samples.emplace_back(a[0] + s * (b[0] - a[0]) + t * (c[0] - a[0]), a[1] + s * (b[1] - a[1]) + t * (c[1] - a[1]), a[2] + s * (b[2] - a[2]) + t * (c[2] - a[2]));
  }
  return samples;
}

// Mean distance from samples to a surface given by dense samples of it (200,000 points: about
// 1 mm apart on a head, so the point-to-surface error is a fraction of a millimetre).
double MeanDistanceTo(const std::vector<openvdb::Vec3d>& surface, const std::vector<openvdb::Vec3d>& samples, const openvdb::Vec3d& shift) {
  OrientedPoints points;
  for (const auto& p : surface) {
    points.positions.insert(points.positions.end(), {float(p.x()), float(p.y()), float(p.z())});
    points.tangents.insert(points.tangents.end(), {1.0f, 0.0f, 0.0f});  // Every point compatible: a plain nearest neighbour.
  }
  const OrientedPointGrid grid(std::move(points), 0.005f);
  double sum = 0;
  const float any[3] = {1.0f, 0.0f, 0.0f};
  for (const auto& p : samples) {
    const openvdb::Vec3d q = p + shift;
    const float position[3] = {float(q.x()), float(q.y()), float(q.z())};
    sum += grid.NearestCompatible(position, any, 0.5f);
  }
  return sum / samples.size();
}

void MeasureHead(const ProceduralHead& head) {
  std::printf("## Head\n\nmesh: %zu vertices, %zu triangles; %zu roots; %zu landmarks\n", head.mesh.num_vertices(), head.mesh.num_faces(), head.num_roots(),
              head.landmarks.size());
  const std::filesystem::path usc_path = std::filesystem::path(HAIR_SHARED_DATA_DIR) / "heads/usc_head/head_model.obj";
  if (!std::filesystem::exists(usc_path)) {
    std::printf("(../shared/data absent: no comparison with the USC head)\n\n");
    return;
  }
  const TriangleMesh usc = ReadTriangleMesh(usc_path);
  const auto a = MeshBounds(head.mesh), b = MeshBounds(usc);
  const char* axis = "xyz";
  for (int k = 0; k < 3; ++k) {
    std::printf("bounding box %c: ours [%.4f, %.4f] (%.4f m), USC [%.4f, %.4f] (%.4f m), ratio %.3f\n", axis[k], a[k], a[3 + k], a[3 + k] - a[k], b[k],
                b[3 + k], b[3 + k] - b[k], (a[3 + k] - a[k]) / (b[3 + k] - b[k]));
  }
  // Alignment: the bounding-box centres.
  const openvdb::Vec3d shift(0.5 * (b[0] + b[3] - a[0] - a[3]), 0.5 * (b[1] + b[4] - a[1] - a[4]), 0.5 * (b[2] + b[5] - a[2] - a[5]));
  const auto ours = SampleSurface(head.mesh, 20000, 1), ours_dense = SampleSurface(head.mesh, 200000, 3);
  const auto theirs = SampleSurface(usc, 20000, 2), theirs_dense = SampleSurface(usc, 200000, 4);
  const double forward = MeanDistanceTo(theirs_dense, ours, shift);
  const double backward = MeanDistanceTo(ours_dense, theirs, -shift);
  std::printf("alignment: translation (%.4f, %.4f, %.4f) m (bounding-box centres)\n", shift.x(), shift.y(), shift.z());
  std::printf("mean surface distance after alignment: ours -> USC %.2f mm, USC -> ours %.2f mm, symmetric %.2f mm\n\n", 1000 * forward, 1000 * backward,
              500 * (forward + backward));
}

void MeasureSpeed(const ProceduralHead& head, int styles, int vertices, const char* label) {
  HairGrowthOptions growth;
  growth.vertices_per_strand = vertices;
  const Stopwatch start;
  std::size_t bytes = 0, inside = 0, inside_1mm = 0, points = 0;
  for (int i = 0; i < styles; ++i) {
    const HairModel model = GrowHairstyle(head, DefaultDatabaseStyle(1, static_cast<std::uint64_t>(i)), growth);
    bytes += WriteCemYukselHair(model).size();
    for (std::size_t v = 0; v < model.num_points(); ++v) {
      const float d = head.distance->Distance(model.point(v));
      inside += d < 0;
      inside_1mm += d < -0.001f;
    }
    points += model.num_points();
  }
  const double seconds = start.Seconds();
  std::printf("%s (%zu strands x %d vertices, %d styles, one core): %.2f styles/s (%.3f s per style), %.2f MB per style; vertices inside the head: %zu "
              "of %zu (%.2g), deeper than 1 mm: %zu\n",
              label, head.num_roots(), vertices, styles, styles / seconds, seconds / styles, bytes / 1e6 / styles, inside, points, double(inside) / points,
              inside_1mm);
}

void MeasureDiversity(int styles, int strands, int vertices, int queries) {
  ProceduralHeadOptions head_options;
  head_options.num_roots = strands;
  const ProceduralHead head = BuildProceduralHead(head_options);
  HairGrowthOptions growth;
  growth.vertices_per_strand = vertices;
  std::vector<OrientedPoints> query_sets;
  std::vector<OrientedPointGrid> grids;
  std::vector<std::string> categories;
  std::vector<double> redraw;  // Distance of each style to itself grown with another random seed.
  auto subsample = [&](const OrientedPoints& all, std::uint64_t seed) {
    OrientedPoints sample;
    SplitMix64 random(seed);
    for (int q = 0; q < queries; ++q) {
      const std::size_t j = static_cast<std::size_t>(random.Next() % all.size());
      sample.positions.insert(sample.positions.end(), &all.positions[3 * j], &all.positions[3 * j] + 3);
      sample.tangents.insert(sample.tangents.end(), &all.tangents[3 * j], &all.tangents[3 * j] + 3);
    }
    return sample;
  };
  for (int i = 0; i < styles; ++i) {
    HairstyleParameters parameters = DefaultDatabaseStyle(1, static_cast<std::uint64_t>(i));
    categories.push_back(parameters.category);
    OrientedPoints all = StrandOrientedPoints(GrowHairstyle(head, parameters, growth));
    query_sets.push_back(subsample(all, static_cast<std::uint64_t>(i) + 77));
    grids.emplace_back(std::move(all), 0.01f);
    parameters.seed ^= 0x5bd1e995u;
    OrientedPoints again = StrandOrientedPoints(GrowHairstyle(head, parameters, growth));
    const OrientedPoints again_queries = subsample(again, static_cast<std::uint64_t>(i) + 99);
    const OrientedPointGrid again_grid(std::move(again), 0.01f);
    redraw.push_back(0.5 * (MeanCompatibleDistance(query_sets.back(), again_grid, 0.5f) + MeanCompatibleDistance(again_queries, grids.back(), 0.5f)));
  }
  const Stopwatch start;
  std::vector<double> pair_distances;
  std::vector<double> nearest(styles, 1e9);
  std::vector<int> nearest_id(styles, -1);
  std::vector<double> directed(std::size_t(styles) * styles, 0);
  for (int a = 0; a < styles; ++a) {
    for (int b = 0; b < styles; ++b) {
      if (a != b) directed[std::size_t(a) * styles + b] = MeanCompatibleDistance(query_sets[a], grids[b], 0.5f);
    }
  }
  for (int a = 0; a < styles; ++a) {
    for (int b = a + 1; b < styles; ++b) {
      const double d = 0.5 * (directed[std::size_t(a) * styles + b] + directed[std::size_t(b) * styles + a]);
      pair_distances.push_back(d);
      if (d < nearest[a]) nearest[a] = d, nearest_id[a] = b;
      if (d < nearest[b]) nearest[b] = d, nearest_id[b] = a;
    }
  }
  auto percentile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(q * (v.size() - 1)))];
  };
  std::printf("\n## Diversity\n\n%d styles of the default database (seed 1), %d strands x %d vertices; Eq. 1 as the mean distance of a query point to the\n"
              "nearest target point with a compatible tangent, symmetrised ((A->B + B->A) / 2), %d query points per style; %.1f s\n",
              styles, strands, vertices, queries, start.Seconds());
  std::printf("pairwise distance (mm): min %.2f  p5 %.2f  p25 %.2f  median %.2f  p75 %.2f  p95 %.2f  max %.2f\n", 1000 * percentile(pair_distances, 0),
              1000 * percentile(pair_distances, 0.05), 1000 * percentile(pair_distances, 0.25), 1000 * percentile(pair_distances, 0.5),
              1000 * percentile(pair_distances, 0.75), 1000 * percentile(pair_distances, 0.95), 1000 * percentile(pair_distances, 1));
  std::printf("nearest-neighbour distance (mm): min %.2f  p5 %.2f  median %.2f  max %.2f\n", 1000 * percentile(nearest, 0), 1000 * percentile(nearest, 0.05),
              1000 * percentile(nearest, 0.5), 1000 * percentile(nearest, 1));
  int below = 0, indistinguishable = 0;
  double worst_ratio = 1e9;
  for (int i = 0; i < styles; ++i) {
    below += nearest[i] < 0.003;
    indistinguishable += nearest[i] <= redraw[i];
    worst_ratio = std::min(worst_ratio, nearest[i] / redraw[i]);
  }
  std::printf("re-draw distance (the same parameters, another per-strand seed; the noise floor) (mm): min %.2f  median %.2f  max %.2f\n",
              1000 * percentile(redraw, 0), 1000 * percentile(redraw, 0.5), 1000 * percentile(redraw, 1));
  std::printf("styles whose nearest neighbour is no farther than their own re-draw (near-duplicates): %d of %d; smallest ratio nearest / re-draw %.2f\n",
              indistinguishable, styles, worst_ratio);
  const int closest = int(std::min_element(nearest.begin(), nearest.end()) - nearest.begin());
  std::printf("styles whose nearest neighbour is closer than 3 mm: %d of %d (closest pair: %d %s and %d %s)\n", below, styles, closest, categories[closest].c_str(),
              nearest_id[closest], categories[nearest_id[closest]].c_str());
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  openvdb::initialize();
  const Stopwatch start;
  ProceduralHeadOptions options;
  const ProceduralHead head = BuildProceduralHead(options);
  std::printf("# synth_measure\n\nhead built in %.2f s (10,000 roots)\n\n", start.Seconds());
  MeasureHead(head);
  std::printf("## Speed, size, collisions\n\n");
  MeasureSpeed(head, quick ? 2 : 8, 100, "full size");
  ProceduralHeadOptions demo_options;
  demo_options.num_roots = 2000;
  const ProceduralHead demo_head = BuildProceduralHead(demo_options);
  MeasureSpeed(demo_head, quick ? 8 : 32, 32, "demo size");
  MeasureDiversity(quick ? 40 : 200, 1000, 24, quick ? 100 : 400);
  return 0;
}
