#include "formats/hair_model.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "base/errors.h"

namespace hair {

void HairModel::AddStrand(std::span<const float> xyz) {
  assert(xyz.size() % 3 == 0 && !xyz.empty());
  if (strand_offsets.empty()) strand_offsets.push_back(0);
  points.insert(points.end(), xyz.begin(), xyz.end());
  strand_offsets.push_back(static_cast<std::uint32_t>(points.size() / 3));
}

void HairModel::Reserve(std::size_t strands, std::size_t num_vertices) {
  strand_offsets.reserve(strands + 1);
  points.reserve(num_vertices * 3);
}

void HairModel::Validate(const std::string& source_name) const {
  auto fail = [&](const std::string& what) { throw ValueError(source_name + ": " + what); };
  if (points.size() % 3 != 0) fail("point array length " + std::to_string(points.size()) + " is not a multiple of 3");
  if (strand_offsets.empty() || strand_offsets.front() != 0) fail("strand offsets must start with 0");
  for (std::size_t s = 0; s + 1 < strand_offsets.size(); ++s) {
    if (strand_offsets[s + 1] <= strand_offsets[s]) {
      fail("strand " + std::to_string(s) + " has no vertices; every strand needs at least 1");
    }
  }
  if (strand_offsets.back() != num_points()) {
    fail("strand offsets end at " + std::to_string(strand_offsets.back()) + " but there are " +
         std::to_string(num_points()) + " points");
  }
  const std::size_t n = num_points();
  if (!colors.empty() && colors.size() != 3 * n) fail("colour array does not have 3 values per point");
  if (!thickness.empty() && thickness.size() != n) fail("thickness array does not have 1 value per point");
  if (!transparency.empty() && transparency.size() != n) fail("transparency array does not have 1 value per point");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i])) fail("point " + std::to_string(i / 3) + " is not finite");
  }
  for (std::size_t i = 0; i < thickness.size(); ++i) {
    if (!std::isfinite(thickness[i]) || thickness[i] < 0) fail("thickness " + std::to_string(i) + " is negative or not finite");
  }
}

void HairModel::Scale(float factor) {
  for (float& x : points) x *= factor;
  for (float& t : thickness) t *= std::abs(factor);
}

BoundingBox ComputeBoundingBox(const HairModel& model) {
  BoundingBox box;
  if (model.num_points() == 0) return box;
  box.empty = false;
  box.min = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  box.max = {std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()};
  for (std::size_t v = 0; v < model.num_points(); ++v) {
    for (int k = 0; k < 3; ++k) {
      box.min[k] = std::min(box.min[k], model.points[3 * v + k]);
      box.max[k] = std::max(box.max[k], model.points[3 * v + k]);
    }
  }
  return box;
}

double StrandLength(const HairModel& model, std::size_t s) {
  double length = 0;
  const std::uint32_t begin = model.strand_offsets[s], end = model.strand_offsets[s + 1];
  for (std::uint32_t v = begin + 1; v < end; ++v) {
    const float* a = model.point(v - 1);
    const float* b = model.point(v);
    length += std::sqrt(double(b[0] - a[0]) * (b[0] - a[0]) + double(b[1] - a[1]) * (b[1] - a[1]) +
                        double(b[2] - a[2]) * (b[2] - a[2]));
  }
  return length;
}

HairStats ComputeHairStats(const HairModel& model) {
  HairStats stats;
  stats.num_strands = model.num_strands();
  stats.num_points = model.num_points();
  stats.bounds = ComputeBoundingBox(model);
  stats.has_colors = model.has_colors();
  stats.has_thickness = model.has_thickness();
  stats.has_transparency = model.has_transparency();
  std::vector<double> lengths;
  lengths.reserve(stats.num_strands);
  std::uint64_t points_sum = 0;
  stats.points_min = std::numeric_limits<std::uint32_t>::max();
  for (std::size_t s = 0; s < stats.num_strands; ++s) {
    const std::uint32_t size = model.strand_size(s);
    if (size < 2) {
      ++stats.num_single_vertex_strands;
      continue;
    }
    lengths.push_back(StrandLength(model, s));
    stats.points_min = std::min(stats.points_min, size);
    stats.points_max = std::max(stats.points_max, size);
    points_sum += size;
  }
  if (lengths.empty()) {
    stats.points_min = 0;
    return stats;
  }
  stats.points_mean = double(points_sum) / lengths.size();
  for (double l : lengths) stats.length_total += l;
  stats.length_mean = stats.length_total / lengths.size();
  auto [min_it, max_it] = std::minmax_element(lengths.begin(), lengths.end());
  stats.length_min = *min_it;
  stats.length_max = *max_it;
  const std::size_t mid = lengths.size() / 2;
  std::nth_element(lengths.begin(), lengths.begin() + mid, lengths.end());
  stats.length_median = lengths[mid];
  if (lengths.size() % 2 == 0) {
    const double lower = *std::max_element(lengths.begin(), lengths.begin() + mid);
    stats.length_median = 0.5 * (stats.length_median + lower);
  }
  return stats;
}

bool SameGeometry(const HairModel& a, const HairModel& b, float tolerance, std::string* why) {
  auto differ = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (a.num_strands() != b.num_strands()) {
    return differ("strand counts differ: " + std::to_string(a.num_strands()) + " vs " + std::to_string(b.num_strands()));
  }
  if (a.strand_offsets != b.strand_offsets) return differ("strand vertex counts differ");
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    if (!(std::abs(a.points[i] - b.points[i]) <= tolerance)) {
      return differ("vertex " + std::to_string(i / 3) + " coordinate " + std::to_string(i % 3) + " differs: " +
                    std::to_string(a.points[i]) + " vs " + std::to_string(b.points[i]));
    }
  }
  return true;
}

}  // namespace hair
