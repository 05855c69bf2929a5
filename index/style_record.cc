#include "index/style_record.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace hair {

OrientedPoints CoarseSamples(const OrientedPoints& samples, int max_points) {
  OrientedPoints coarse;
  if (max_points <= 0 || samples.size() == 0) return coarse;
  // One sample per occupied (cell, direction class), first come first kept.
  auto pick = [&](double cell) {
    std::unordered_set<std::uint64_t> seen;
    std::vector<std::size_t> kept;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const float* p = &samples.positions[3 * i];
      const float* t = &samples.tangents[3 * i];
      int axis = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(t[k]) > std::abs(t[axis])) axis = k;
      }
      std::uint64_t key = std::uint64_t(2 * axis + (t[axis] < 0 ? 1 : 0));
      for (int k = 0; k < 3; ++k) key = key * 0x100000ull + (std::uint64_t(std::int64_t(std::floor(p[k] / cell)) + 0x80000) & 0xfffffull);
      if (seen.insert(key).second) kept.push_back(i);
    }
    return kept;
  };
  // Occupied cells go as the inverse square of the cell size (samples lie on a surface): a first
  // count at 5 mm predicts the size, then steps of 2^(1/4) until the points fit.
  double cell = 0.005;
  std::vector<std::size_t> kept = pick(cell);
  if (kept.size() > std::size_t(max_points)) {
    cell = std::max(cell, 0.9 * cell * std::sqrt(double(kept.size()) / max_points));
    for (kept = pick(cell); kept.size() > std::size_t(max_points) && cell < 10; kept = pick(cell)) cell *= 1.1892;
  }
  if (kept.size() > std::size_t(max_points)) kept.resize(std::size_t(max_points));
  for (std::size_t i : kept) {
    coarse.positions.insert(coarse.positions.end(), &samples.positions[3 * i], &samples.positions[3 * i] + 3);
    coarse.tangents.insert(coarse.tangents.end(), &samples.tangents[3 * i], &samples.tangents[3 * i] + 3);
  }
  return coarse;
}

}  // namespace hair
