#include "formats/oriented_points.h"

#include <algorithm>
#include <cmath>

namespace hair {

OrientedPoints StrandOrientedPoints(const HairModel& model) {
  OrientedPoints out;
  out.positions.reserve(model.points.size());
  out.tangents.reserve(model.points.size());
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    const std::uint32_t begin = model.strand_begin(s), end = model.strand_offsets[s + 1];
    if (end - begin < 2) continue;
    for (std::uint32_t v = begin; v < end; ++v) {
      const float* a = model.point(v > begin ? v - 1 : v);
      const float* b = model.point(v + 1 < end ? v + 1 : v);
      float t[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const float n = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
      if (n <= 0) continue;
      const float* p = model.point(v);
      out.positions.insert(out.positions.end(), p, p + 3);
      out.tangents.insert(out.tangents.end(), {t[0] / n, t[1] / n, t[2] / n});
    }
  }
  return out;
}

OrientedPoints SampleStrandsByArcLength(const HairModel& model, double spacing) {
  OrientedPoints out;
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    const std::uint32_t begin = model.strand_begin(s), end = model.strand_offsets[s + 1];
    if (end - begin < 2) continue;
    const double length = StrandLength(model, s);
    if (length <= 0) continue;
    // Samples at 0, spacing, 2 spacing, ... and the tip when it is not (nearly) one of them.
    const int whole = int(std::floor(length / spacing + 1e-6));
    const bool add_tip = length - whole * spacing > 0.01 * spacing;
    const int samples = whole + 1 + (add_tip ? 1 : 0);
    double walked = 0;  // Arc length at the start of the current segment.
    std::uint32_t v = begin;
    for (int i = 0; i < samples; ++i) {
      const double target = i <= whole ? std::min(i * spacing, length) : length;
      // Advance to the segment holding `target`.
      while (v + 2 < end) {
        const float* a = model.point(v);
        const float* b = model.point(v + 1);
        const double segment = std::sqrt(double(b[0] - a[0]) * (b[0] - a[0]) + double(b[1] - a[1]) * (b[1] - a[1]) + double(b[2] - a[2]) * (b[2] - a[2]));
        if (walked + segment >= target) break;
        walked += segment;
        ++v;
      }
      const float* a = model.point(v);
      const float* b = model.point(v + 1);
      const double d[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
      const double segment = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double t = segment > 0 ? std::clamp((target - walked) / segment, 0.0, 1.0) : 0.0;
      if (segment <= 0) continue;
      out.positions.insert(out.positions.end(), {float(a[0] + t * d[0]), float(a[1] + t * d[1]), float(a[2] + t * d[2])});
      out.tangents.insert(out.tangents.end(), {float(d[0] / segment), float(d[1] / segment), float(d[2] / segment)});
    }
  }
  return out;
}

}  // namespace hair
