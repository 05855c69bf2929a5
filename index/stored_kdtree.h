// A k-d tree that is stored as nothing but the order of its points, so that opening a style's
// samples costs no build (retrieval's exact stage opens hundreds per query).
//
// The tree over points [lo, hi) with box B: when it holds more than kStoredKdTreeLeafSize points,
// its split axis is B's longest (the smallest axis on ties), its split point the one at
// m = lo + (hi - lo) / 2, every point of [lo, m) is at or below that point's coordinate on the axis
// and every point of (m, hi) at or above; the two halves are trees with B cut at the split. B at the
// root is the points' bounding box. The shard writer puts each style's samples in this order
// (`OrderForStoredKdTree`, on the values a reader decodes), and a reader searches them as they come.
//
// Measured (benchmarks/RESULTS.md, "Retrieval"): rebuilding FLANN's tree took 2.4 ms per style of
// 20,000 samples, more than the rest of an exact evaluation. FLANN's tree stays the reference that
// `hairindex verify` and the tests compare this one against.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/oriented_points.h"
#include "index/oriented_point_kdtree.h"

namespace hair {

inline constexpr std::size_t kStoredKdTreeLeafSize = 8;

/// The permutation that puts `points` in stored k-d tree order: element j of the result is the
/// index of the point that goes to position j. Deterministic (ties by index).
std::vector<std::uint32_t> OrderForStoredKdTree(const OrientedPoints& points);

/// Applies a permutation from OrderForStoredKdTree to rows of `columns` values.
template <typename T>
std::vector<T> PermuteRows(const std::vector<T>& values, const std::vector<std::uint32_t>& order, std::size_t columns) {
  std::vector<T> out(values.size());
  for (std::size_t j = 0; j < order.size(); ++j) {
    for (std::size_t k = 0; k < columns; ++k) out[columns * j + k] = values[columns * order[j] + k];
  }
  return out;
}

/// Searches points that are in stored k-d tree order; exact, with the same queries and results as
/// OrientedPointKdTree (indices are positions in the stored order; ties go to the smaller).
class StoredKdTree {
 public:
  using Neighbour = OrientedPointKdTree::Neighbour;

  /// Takes points in stored order (not checked here: see CheckOrder). At most 2^32 - 2.
  explicit StoredKdTree(OrientedPoints points_in_tree_order);

  Neighbour Nearest(const float position[3]) const;
  /// The nearest point whose tangent u has tangent . u > 0, closer than `max_distance` (metres);
  /// kNone when there is none.
  Neighbour NearestCompatible(const float position[3], const float tangent[3], float max_distance = 1e30f) const;

  /// Empty when the points are in stored k-d tree order; otherwise where they are not.
  std::string CheckOrder() const;

  const OrientedPoints& points() const { return points_; }
  std::size_t size() const { return points_.size(); }

 private:
  OrientedPoints points_;
  float root_box_[6] = {0, 0, 0, 0, 0, 0};
  std::vector<std::uint8_t> axes_;  // Split axes of the internal nodes, as a heap (root 1).
};

}  // namespace hair
