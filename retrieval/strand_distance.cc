#include "retrieval/strand_distance.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace hair {
namespace {

template <typename Tree>
double Eq1(const OrientedPoints& query, const Tree& style, double point_cap, double give_up_above) {
  double sum = 0;
  std::uint32_t previous = OrientedPointKdTree::Neighbour::kNone;
  const std::vector<float>& points = style.points().positions;
  const std::vector<float>& tangents = style.points().tangents;
  for (std::size_t i = 0; i < query.size(); ++i) {
    const float* q = &query.positions[3 * i];
    const float* t = &query.tangents[3 * i];
    // Nothing farther than the remaining budget can keep the style in the running.
    const double budget = give_up_above - sum;
    double bound = std::isfinite(budget) ? std::min(budget, point_cap) : point_cap;
    // Consecutive query points lie along a strand, a few millimetres apart: the previous point's
    // match, when it is compatible here too, bounds this point's distance, and a tight bound
    // spares the search most of the tree. Exact: the search still finds the nearest.
    bool warm = false;
    if (previous != OrientedPointKdTree::Neighbour::kNone) {
      const float* p = &points[3 * std::size_t(previous)];
      const float* u = &tangents[3 * std::size_t(previous)];
      if (u[0] * t[0] + u[1] * t[1] + u[2] * t[2] > 0) {
        const double d = std::sqrt(double(p[0] - q[0]) * (p[0] - q[0]) + double(p[1] - q[1]) * (p[1] - q[1]) + double(p[2] - q[2]) * (p[2] - q[2]));
        if (d < bound) {
          bound = d;
          warm = true;
        }
      }
    }
    auto nearest = style.NearestCompatible(q, t, float(bound * 1.0001) + (warm ? 1e-6f : 0.0f));
    if (warm && nearest.index == OrientedPointKdTree::Neighbour::kNone) {
      // Rounding lost the previous match at the edge of the bound: search as without it.
      bound = std::isfinite(budget) ? std::min(budget, point_cap) : point_cap;
      nearest = style.NearestCompatible(q, t, float(bound * 1.0001));
    }
    previous = nearest.index;
    // Not found within the bound: the point counts the cap, which exceeds the budget when the bound is it.
    sum += nearest.index == OrientedPointKdTree::Neighbour::kNone ? point_cap
                                                                   : std::min(std::sqrt(double(nearest.squared_distance)), point_cap);
    if (sum > give_up_above) return std::numeric_limits<double>::infinity();
  }
  return sum;
}

}  // namespace

double StrandDistance(const OrientedPoints& query, const OrientedPointKdTree& style, double point_cap, double give_up_above) {
  return Eq1(query, style, point_cap, give_up_above);
}

double StrandDistance(const OrientedPoints& query, const StoredKdTree& style, double point_cap, double give_up_above) {
  return Eq1(query, style, point_cap, give_up_above);
}

OrientedPoints Translated(const OrientedPoints& points, const std::array<float, 3>& shift) {
  OrientedPoints out = points;
  for (std::size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 3; ++k) out.positions[3 * i + std::size_t(k)] += shift[std::size_t(k)];
  return out;
}

std::array<float, 3> AlignQueryTranslation(const OrientedPoints& query, const StoredKdTree& style, int rounds, double match_distance, double max_shift) {
  std::array<float, 3> shift{0, 0, 0};
  std::array<std::vector<float>, 3> offsets;
  for (int round = 0; round < rounds; ++round) {
    for (auto& o : offsets) o.clear();
    for (std::size_t i = 0; i < query.size(); ++i) {
      const float p[3] = {query.positions[3 * i] + shift[0], query.positions[3 * i + 1] + shift[1], query.positions[3 * i + 2] + shift[2]};
      const auto nearest = style.NearestCompatible(p, &query.tangents[3 * i], float(match_distance));
      if (nearest.index == OrientedPointKdTree::Neighbour::kNone) continue;
      for (int k = 0; k < 3; ++k) offsets[std::size_t(k)].push_back(style.points().positions[3 * std::size_t(nearest.index) + std::size_t(k)] - p[k]);
    }
    if (offsets[0].size() < 8) break;
    std::array<float, 3> step{};
    for (std::size_t k = 0; k < 3; ++k) {
      std::vector<float>& v = offsets[k];
      std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
      step[k] = v[v.size() / 2];
    }
    for (std::size_t k = 0; k < 3; ++k) shift[k] += step[k];
    const double length = std::hypot(shift[0], shift[1], shift[2]);
    if (length > max_shift)
      for (float& s : shift) s = float(s * max_shift / length);
    if (std::hypot(step[0], step[1], step[2]) < 2e-4) break;
  }
  return shift;
}

}  // namespace hair
