#include "retrieval/oriented_point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hair {

OrientedPointGrid::OrientedPointGrid(OrientedPoints points, float cell_size) : points_(std::move(points)), cell_size_(cell_size) {
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (std::size_t i = 0; i < points_.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const float x = points_.positions[3 * i + k];
      lo[k] = i == 0 ? x : std::min(lo[k], x);
      hi[k] = i == 0 ? x : std::max(hi[k], x);
    }
  }
  for (int k = 0; k < 3; ++k) {
    origin_[k] = lo[k];
    dims_[k] = std::max(1, int(std::floor((hi[k] - lo[k]) / cell_size_)) + 1);
  }
  const std::size_t cells = std::size_t(dims_[0]) * dims_[1] * dims_[2];
  std::vector<std::uint32_t> cell_of(points_.size());
  cell_start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int((points_.positions[3 * i + k] - origin_[k]) / cell_size_), 0, dims_[k] - 1);
    cell_of[i] = static_cast<std::uint32_t>((std::size_t(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(points_.size());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < points_.size(); ++i) order_[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
}

float OrientedPointGrid::NearestCompatible(const float position[3], const float tangent[3], float max_distance) const {
  if (points_.size() == 0) return max_distance;
  int centre[3];
  for (int k = 0; k < 3; ++k) centre[k] = int(std::floor((position[k] - origin_[k]) / cell_size_));
  float best2 = max_distance * max_distance;
  const int max_ring = int(std::ceil(max_distance / cell_size_)) + 1;
  for (int ring = 0; ring <= max_ring; ++ring) {
    // Every cell of ring r is at least (r - 1) cells away from the query: stop once that bound
    // exceeds the best distance found.
    const float bound = std::max(0, ring - 1) * cell_size_;
    if (bound * bound > best2) break;
    for (int dz = -ring; dz <= ring; ++dz) {
      const int z = centre[2] + dz;
      if (z < 0 || z >= dims_[2]) continue;
      for (int dy = -ring; dy <= ring; ++dy) {
        const int y = centre[1] + dy;
        if (y < 0 || y >= dims_[1]) continue;
        const bool face = std::abs(dz) == ring || std::abs(dy) == ring;
        for (int dx = -ring; dx <= ring; dx += (face ? 1 : std::max(1, 2 * ring))) {
          const int x = centre[0] + dx;
          if (x < 0 || x >= dims_[0]) continue;
          const std::size_t cell = (std::size_t(z) * dims_[1] + y) * dims_[0] + x;
          for (std::uint32_t i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
            const std::uint32_t j = order_[i];
            const float* t = &points_.tangents[3 * j];
            if (t[0] * tangent[0] + t[1] * tangent[1] + t[2] * tangent[2] <= 0) continue;
            const float* p = &points_.positions[3 * j];
            const float d2 = (p[0] - position[0]) * (p[0] - position[0]) + (p[1] - position[1]) * (p[1] - position[1]) +
                             (p[2] - position[2]) * (p[2] - position[2]);
            best2 = std::min(best2, d2);
          }
        }
      }
    }
  }
  return std::sqrt(best2);
}

double MeanCompatibleDistance(const OrientedPoints& query, const OrientedPointGrid& target, float max_distance) {
  if (query.size() == 0) return 0.0;
  double sum = 0;
  for (std::size_t i = 0; i < query.size(); ++i) sum += target.NearestCompatible(&query.positions[3 * i], &query.tangents[3 * i], max_distance);
  return sum / double(query.size());
}

}  // namespace hair
