// Exact nearest "compatible" neighbour over oriented points, the inner step of the paper's
// strand distance (Eq. 1): for a query point with unit tangent t, the nearest point whose tangent
// u has t . u > 0. A uniform grid searched in rings of cells, stopping when no unvisited cell can
// hold anything closer than the best compatible point found: exact, not approximate.
#pragma once

#include <cstdint>
#include <vector>

#include "formats/oriented_points.h"

namespace hair {

class OrientedPointGrid {
 public:
  /// @param cell_size  grid cell edge, metres (about the typical neighbour distance works best).
  OrientedPointGrid(OrientedPoints points, float cell_size);

  /// Distance (metres) to the nearest point whose tangent has a positive dot product with
  /// `tangent`; `max_distance` when there is none within it.
  float NearestCompatible(const float position[3], const float tangent[3], float max_distance) const;

  const OrientedPoints& points() const { return points_; }

 private:
  OrientedPoints points_;
  float cell_size_;
  int dims_[3];
  float origin_[3];
  std::vector<std::uint32_t> cell_start_;  // CSR layout: points of cell c are order_[start[c], start[c+1]).
  std::vector<std::uint32_t> order_;
};

/// The paper's Eq. 1 from `query` to `target`, divided by the number of query points: the mean
/// distance of a query point to its nearest compatible target point, metres. Points farther than
/// `max_distance` count as `max_distance`.
double MeanCompatibleDistance(const OrientedPoints& query, const OrientedPointGrid& target, float max_distance);

}  // namespace hair
