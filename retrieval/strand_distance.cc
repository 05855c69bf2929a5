#include "retrieval/strand_distance.h"

#include <algorithm>
#include <cmath>

namespace hair {
namespace {

template <typename Tree>
double Eq1(const OrientedPoints& query, const Tree& style, double point_cap, double give_up_above) {
  double sum = 0;
  for (std::size_t i = 0; i < query.size(); ++i) {
    // Nothing farther than the remaining budget can keep the style in the running.
    const double budget = give_up_above - sum;
    const double bound = std::isfinite(budget) ? std::min(budget, point_cap) : point_cap;
    const auto nearest = style.NearestCompatible(&query.positions[3 * i], &query.tangents[3 * i], float(bound * 1.0001));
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

}  // namespace hair
