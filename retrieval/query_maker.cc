#include "retrieval/query_maker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/errors.h"
#include "formats/example_model.h"
#include "index/oriented_point_kdtree.h"

namespace hair {
namespace {

double AzimuthDegrees(const float* p, const std::array<double, 3>& centre) {
  return std::atan2(double(p[0]) - centre[0], double(p[2]) - centre[2]) * 180.0 / M_PI;
}

// Pieces shorter than this are dropped, metres (a buzz cut's strands are about a centimetre).
constexpr double kShortestFragment = 0.003;

struct Fragment {
  std::uint32_t begin, end;  // Vertex range [begin, end) of the style.
};

}  // namespace

void QueryMakerOptions::Check() const {
  if (!(azimuth_min < azimuth_max) || azimuth_min < -180 || azimuth_max > 180) throw ValueError("query maker: azimuths must satisfy -180 <= min < max <= 180");
  if (!(hull_view_elevation >= -90 && hull_view_elevation <= 90)) throw ValueError("query maker: the hull view elevation must be in [-90, 90] degrees");
  if (!(outer_distance > 0) || fragments < 1 || !(fragment_length_min > 0 && fragment_length_min <= fragment_length_max)) throw ValueError("query maker: bad fragment options");
  if (!(noise_min >= 0 && noise_min <= noise_max) || !(flip_fraction >= 0 && flip_fraction <= 1) || !(sample_spacing > 0)) throw ValueError("query maker: bad noise, flip or spacing");
}

MadeQuery MakeVideoLikeQuery(const HairModel& style, const TriangleMesh& rough_mesh, const QueryMakerOptions& options) {
  options.Check();
  // Visible: near the outer surface (the rough mesh has no inner layer) and within the azimuths.
  OrientedPoints mesh_points;
  mesh_points.positions = rough_mesh.vertices;
  mesh_points.tangents.assign(rough_mesh.vertices.size(), 0.0f);
  const OrientedPointKdTree surface(std::move(mesh_points));
  // Coarse rough meshes (long styles are built with coarser voxels) sit farther from the strands.
  double edge_sum = 0;
  for (std::size_t f = 0; f < rough_mesh.num_faces(); ++f) {
    const float* p = &rough_mesh.vertices[3 * rough_mesh.faces[3 * f]];
    const float* q = &rough_mesh.vertices[3 * rough_mesh.faces[3 * f + 1]];
    edge_sum += std::sqrt(double(p[0] - q[0]) * (p[0] - q[0]) + double(p[1] - q[1]) * (p[1] - q[1]) + double(p[2] - q[2]) * (p[2] - q[2]));
  }
  const double mean_edge = rough_mesh.num_faces() ? edge_sum / double(rough_mesh.num_faces()) : 0.0;
  const double outer = std::max(options.outer_distance, 1.5 * mean_edge);
  const float outer2 = float(outer * outer);
  std::vector<std::uint8_t> visible(style.num_points(), 0);
  for (std::size_t v = 0; v < style.num_points(); ++v) {
    const float* p = style.point(v);
    const double azimuth = AzimuthDegrees(p, options.centre);
    if (azimuth < options.azimuth_min || azimuth > options.azimuth_max) continue;
    const auto nearest = surface.Nearest(p);
    visible[v] = nearest.index != OrientedPointKdTree::Neighbour::kNone && nearest.squared_distance <= outer2;
  }
  // Runs of visible vertices, cut into fragments of random arc length.
  SplitMix64 random(options.seed * 0x9e3779b97f4a7c15ull + 17);
  std::vector<Fragment> fragments;
  for (std::size_t s = 0; s < style.num_strands(); ++s) {
    const std::uint32_t begin = style.strand_begin(s), end = style.strand_offsets[s + 1];
    std::uint32_t v = begin;
    while (v < end) {
      while (v < end && !visible[v]) ++v;
      std::uint32_t run_end = v;
      while (run_end < end && visible[run_end]) ++run_end;
      // Cut [v, run_end) into pieces.
      std::uint32_t piece = v;
      while (run_end - piece >= 2) {
        const double target = random.Uniform(options.fragment_length_min, options.fragment_length_max);
        double length = 0;
        std::uint32_t last = piece + 1;
        for (; last < run_end; ++last) {
          const float* a = style.point(last - 1);
          const float* b = style.point(last);
          length += std::sqrt(double(b[0] - a[0]) * (b[0] - a[0]) + double(b[1] - a[1]) * (b[1] - a[1]) + double(b[2] - a[2]) * (b[2] - a[2]));
          if (length >= target) break;
        }
        last = std::min(last + 1, run_end);
        // Short runs (short hair) give one piece each: a video sees those too.
        if (last - piece >= 2 && length >= kShortestFragment) fragments.push_back({piece, last});
        piece = last;
      }
      v = run_end;
    }
  }
  // A random choice of them (Fisher-Yates on a deterministic stream), in the style's order.
  for (std::size_t i = 0; i + 1 < fragments.size() && i < std::size_t(options.fragments); ++i) {
    const std::size_t j = i + std::size_t(random.Uniform() * double(fragments.size() - i));
    std::swap(fragments[i], fragments[std::min(j, fragments.size() - 1)]);
  }
  fragments.resize(std::min(fragments.size(), std::size_t(options.fragments)));
  std::sort(fragments.begin(), fragments.end(), [](const Fragment& a, const Fragment& b) { return a.begin < b.begin; });

  MadeQuery made;
  for (const Fragment& f : fragments) {
    const double sigma = random.Uniform(options.noise_min, options.noise_max);
    const bool flip = random.Uniform() < options.flip_fraction;
    // Reconstruction errors are correlated along a strand (depth from neighbouring pixels): an
    // offset drawn at each end and blended along the fragment, plus a fifth of it per vertex.
    double head[3], tail[3];
    for (int k = 0; k < 3; ++k) {
      head[k] = sigma * random.Gaussian();
      tail[k] = sigma * random.Gaussian();
    }
    std::vector<float> points;
    const double last = double(f.end - f.begin - 1);
    for (std::uint32_t v = f.begin; v < f.end; ++v) {
      const double t = last > 0 ? double(v - f.begin) / last : 0.0;
      for (int k = 0; k < 3; ++k) points.push_back(float(style.point(v)[k] + (1 - t) * head[k] + t * tail[k] + 0.2 * sigma * random.Gaussian()));
    }
    if (flip) {
      for (std::size_t a = 0, b = points.size() / 3 - 1; a < b; ++a, --b) {
        for (int k = 0; k < 3; ++k) std::swap(points[3 * a + k], points[3 * b + k]);
      }
    }
    made.fragments.points.insert(made.fragments.points.end(), points.begin(), points.end());
    made.fragments.strand_offsets.push_back(std::uint32_t(made.fragments.points.size() / 3));
  }
  made.query.strands = SampleStrandsByArcLength(made.fragments, options.sample_spacing);

  // X_h: the rough mesh's faces that face at least one camera.
  std::vector<std::array<double, 3>> views;
  const double elevation = options.hull_view_elevation * M_PI / 180;
  for (int k = 0; k <= 32; ++k) {
    const double azimuth = (options.azimuth_min + (options.azimuth_max - options.azimuth_min) * k / 32.0) * M_PI / 180;
    views.push_back({std::sin(azimuth) * std::cos(elevation), std::sin(elevation), std::cos(azimuth) * std::cos(elevation)});
  }
  TriangleMesh hull;
  std::vector<std::uint32_t> remap(rough_mesh.num_vertices(), std::numeric_limits<std::uint32_t>::max());
  for (std::size_t f = 0; f < rough_mesh.num_faces(); ++f) {
    const float* a = &rough_mesh.vertices[3 * rough_mesh.faces[3 * f]];
    const float* b = &rough_mesh.vertices[3 * rough_mesh.faces[3 * f + 1]];
    const float* c = &rough_mesh.vertices[3 * rough_mesh.faces[3 * f + 2]];
    const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]}, w[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
    const double normal[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    bool seen = false;
    for (const auto& d : views) seen = seen || normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2] > 0;
    if (!seen) continue;
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = rough_mesh.faces[3 * f + c];
      if (remap[v] == std::numeric_limits<std::uint32_t>::max()) {
        remap[v] = std::uint32_t(hull.num_vertices());
        hull.vertices.insert(hull.vertices.end(), &rough_mesh.vertices[3 * v], &rough_mesh.vertices[3 * v] + 3);
      }
      hull.faces.push_back(remap[v]);
    }
  }
  made.query.hull = std::move(hull);
  return made;
}

}  // namespace hair
