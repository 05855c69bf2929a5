#include "retrieval/retrieve_2d.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "base/errors.h"
#include "base/timer.h"
#include "index/oriented_point_kdtree.h"
#include "retrieval/strand_distance.h"
#include "retrieval/top_k.h"

namespace hair {

void Retrieval2DOptions::Check() const {
  if (azimuths.empty()) throw ValueError("2D retrieval: at least one frame azimuth is needed");
  for (double a : azimuths) {
    if (!(a >= -180 && a <= 180)) throw ValueError("2D retrieval: frame azimuths must be in [-180, 180] degrees");
  }
  if (!(head_radius >= 0) || !(pixel > 0) || !(depth_tolerance >= 0) || !(min_projected_tangent >= 0 && min_projected_tangent < 1)) {
    throw ValueError("2D retrieval: bad head radius, pixel, depth tolerance or tangent threshold");
  }
  if (!(point_cap > 0) || top_k < 1 || jobs < 0) throw ValueError("2D retrieval: bad point cap, -k or jobs");
}

std::vector<ProjectedView> ProjectIntoViews(const OrientedPoints& points, const Retrieval2DOptions& options, bool self_occlusion) {
  options.Check();
  const double radius2 = options.head_radius * options.head_radius;
  std::vector<ProjectedView> views;
  struct Projected {
    float x, y, depth, tx, ty;
  };
  std::vector<Projected> seen;
  for (double azimuth : options.azimuths) {
    const double a = azimuth * M_PI / 180.0;
    // Towards the camera, and the image's right; up is +y.
    const double dx = std::sin(a), dz = std::cos(a), rx = std::cos(a), rz = -std::sin(a);
    seen.clear();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const float* p = &points.positions[3 * i];
      const float* t = &points.tangents[3 * i];
      const double px = p[0] - options.centre[0], py = p[1] - options.centre[1], pz = p[2] - options.centre[2];
      const double x = px * rx + pz * rz, y = py, depth = px * dx + pz * dz;
      // The ray towards the camera meets the head sphere: hidden.
      const double off_axis2 = x * x + y * y;
      if (off_axis2 < radius2 && depth < std::sqrt(radius2 - off_axis2)) continue;
      const double tx = t[0] * rx + t[2] * rz, ty = t[1];
      const double length = std::sqrt(tx * tx + ty * ty);
      if (length < options.min_projected_tangent) continue;
      seen.push_back({float(x), float(y), float(depth), float(tx / length), float(ty / length)});
    }
    if (self_occlusion && !seen.empty()) {
      // The front depth per cell; what lies more than the tolerance behind it is hidden.
      std::unordered_map<std::int64_t, float> front;
      auto cell = [&](const Projected& s) {
        return (std::int64_t(std::floor(s.x / options.pixel)) << 32) ^ (std::int64_t(std::floor(s.y / options.pixel)) & 0xffffffffll);
      };
      for (const Projected& s : seen) {
        auto [it, inserted] = front.try_emplace(cell(s), s.depth);
        if (!inserted) it->second = std::max(it->second, s.depth);
      }
      const float tolerance = float(options.depth_tolerance);
      std::erase_if(seen, [&](const Projected& s) { return s.depth < front.at(cell(s)) - tolerance; });
    }
    ProjectedView view;
    view.positions.reserve(3 * seen.size());
    view.tangents.reserve(3 * seen.size());
    for (const Projected& s : seen) {
      view.positions.insert(view.positions.end(), {s.x, s.y, 0.0f});
      view.tangents.insert(view.tangents.end(), {s.tx, s.ty, 0.0f});
    }
    views.push_back(std::move(view));
  }
  return views;
}

double StrandDistance2D(const std::vector<ProjectedView>& query, const std::vector<ProjectedView>& style, double point_cap, double give_up_above) {
  if (query.size() != style.size()) throw ValueError("2D strand distance: the query has " + std::to_string(query.size()) + " frames and the style " + std::to_string(style.size()));
  double sum = 0;
  for (std::size_t v = 0; v < query.size(); ++v) {
    if (query[v].size() == 0) continue;
    // Eq. 1 within the frame, with what is left of the budget.
    sum += StrandDistance(query[v], OrientedPointKdTree(style[v]), point_cap, give_up_above - sum);
    if (sum > give_up_above) return std::numeric_limits<double>::infinity();
  }
  return sum;
}

Retrieval2DResult Retrieve2D(const HairIndex& index, const OrientedPoints& query_strands, const std::vector<std::size_t>& candidates, const Retrieval2DOptions& options) {
  options.Check();
  const Stopwatch start;
  const std::vector<ProjectedView> query = ProjectIntoViews(query_strands, options, /*self_occlusion=*/false);
  Retrieval2DResult result;
  result.candidates = candidates.size();
  for (const ProjectedView& v : query) result.query_points += v.size();
  if (result.query_points == 0) throw ValueError("2D retrieval: no query point is seen in any frame");
  TopK top(std::size_t(options.top_k));
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t c) {
      const std::size_t i = candidates[c];
      const double distance = StrandDistance2D(query, ProjectIntoViews(index.ReadSamples(i), options, /*self_occlusion=*/true), options.point_cap, top.Threshold());
      if (std::isfinite(distance)) top.Offer(i, distance);
    });
  });
  for (const auto& [distance, i] : top.Sorted()) {
    const StyleRecord& s = index.style(i);
    result.ranked.push_back({i, s.style_id, s.source_path, distance, distance / double(result.query_points)});
  }
  result.seconds_total = start.Seconds();
  return result;
}

}  // namespace hair
