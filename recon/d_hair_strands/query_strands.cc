#include "recon/d_hair_strands/query_strands.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "formats/vec3.h"

namespace hair {

void QueryStrandOptions::Check() const {
  if (!(peak_distance > 0 && reference_head_width > 0 && head_width > 0)) throw ValueError("query strands: peak distance and head widths must be positive");
  if (depth_median < 1 || depth_median > 99) throw ValueError("query strands: the depth median must be in [1, 99] vertices");
  if (target_strands < 1) throw ValueError("query strands: the target strand count must be at least 1");
  if (!(merge_distance > 0 && merge_growth > 1 && max_merge_distance >= merge_distance)) throw ValueError("query strands: bad merge distances");
  if (!(absorb_fraction > 0 && absorb_fraction <= 1)) throw ValueError("query strands: the absorb fraction must be in (0, 1]");
  if (!(spacing > 0 && output_spacing >= spacing) || !(min_length >= 0)) throw ValueError("query strands: bad spacings or minimum length");
}

namespace {

using Polyline = std::vector<Vec3>;

double Distance(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

double Length(const Polyline& line) {
  double total = 0;
  for (std::size_t i = 1; i < line.size(); ++i) total += Distance(line[i - 1], line[i]);
  return total;
}

Polyline Resample(const Polyline& line, double spacing) {
  Polyline out;
  if (line.empty()) return out;
  out.push_back(line[0]);
  double carried = 0;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const double d = Distance(line[i - 1], line[i]);
    double t = spacing - carried;
    while (t <= d) {
      const double f = t / d;
      out.push_back({line[i - 1][0] + f * (line[i][0] - line[i - 1][0]), line[i - 1][1] + f * (line[i][1] - line[i - 1][1]),
                     line[i - 1][2] + f * (line[i][2] - line[i - 1][2])});
      t += spacing;
    }
    carried = d - (t - spacing);
  }
  if (Distance(out.back(), line.back()) > 0.25 * spacing) out.push_back(line.back());
  return out;
}

Vec3 Tangent(const Polyline& line, std::size_t i) {
  const Vec3& a = line[i == 0 ? 0 : i - 1];
  const Vec3& b = line[std::min(line.size() - 1, i + 1)];
  const double d = std::max(1e-12, Distance(a, b));
  return {(b[0] - a[0]) / d, (b[1] - a[1]) / d, (b[2] - a[2]) / d};
}


}  // namespace

std::vector<Polyline> LiftStrands(const std::vector<Strand2d>& strands, const cv::Mat& depth, const CameraRig& rig, std::size_t frame,
                                  const QueryStrandOptions& options) {
  options.Check();
  CV_Assert(depth.type() == CV_32F);
  const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames[frame]);
  const double peak = options.peak_distance * options.head_width / options.reference_head_width;
  std::vector<Polyline> out;
  auto flush = [&](Polyline& piece) {
    if (piece.size() >= 2 && Length(piece) >= options.min_length) out.push_back(Resample(piece, options.spacing));
    piece.clear();
  };
  for (const Strand2d& strand : strands) {
    // Depth per 2D point, median-filtered along the strand over the points that have one.
    std::vector<double> z(strand.size(), 0);
    for (std::size_t i = 0; i < strand.size(); ++i) {
      const int x = int(std::lround(strand[i].x)), y = int(std::lround(strand[i].y));
      if (x >= 0 && y >= 0 && x < depth.cols && y < depth.rows) z[i] = depth.at<float>(y, x);
    }
    std::vector<double> filtered(z.size(), 0);
    const int half = options.depth_median / 2;
    for (std::size_t i = 0; i < z.size(); ++i) {
      if (z[i] <= 0) continue;
      std::vector<double> window;
      for (int k = -half; k <= half; ++k) {
        const std::ptrdiff_t j = std::ptrdiff_t(i) + k;
        if (j >= 0 && j < std::ptrdiff_t(z.size()) && z[std::size_t(j)] > 0) window.push_back(z[std::size_t(j)]);
      }
      std::nth_element(window.begin(), window.begin() + std::ptrdiff_t(window.size() / 2), window.end());
      filtered[i] = window[window.size() / 2];
    }
    Polyline piece;
    for (std::size_t i = 0; i < strand.size(); ++i) {
      if (filtered[i] <= 0) {
        flush(piece);
        continue;
      }
      const std::array<double, 6> ray = PixelRay(in, rig.frames[frame].world_to_camera, strand[i].x, strand[i].y);
      // The ray's direction has unit length; camera z along it is its dot with the optical axis.
      const auto& m = rig.frames[frame].world_to_camera;
      const double axis_z = m[8] * ray[3] + m[9] * ray[4] + m[10] * ray[5];
      const double t = filtered[i] / std::max(1e-9, axis_z);
      const Vec3 p{ray[0] + t * ray[3], ray[1] + t * ray[4], ray[2] + t * ray[5]};
      // A peak: too far from the previous vertex for one pixel step.
      if (!piece.empty() && Distance(piece.back(), p) > peak) flush(piece);
      piece.push_back(p);
    }
    flush(piece);
  }
  return out;
}

std::size_t OrientStrands(std::vector<Polyline>& strands, const QueryStrandOptions& options) {
  std::size_t flipped = 0;
  for (Polyline& line : strands) {
    std::size_t against = 0;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const Vec3 away{line[i][0] - options.crown[0], line[i][1] - options.crown[1], line[i][2] - options.crown[2]};
      if (Dot(Tangent(line, i), away) < 0) ++against;
    }
    if (2 * against > line.size()) {
      std::reverse(line.begin(), line.end());
      ++flipped;
    }
  }
  return flipped;
}

HairModel MergeStrands(std::vector<Polyline> strands, const QueryStrandOptions& options) {
  options.Check();
  double radius = options.merge_distance;
  const double cos_same = std::cos(M_PI / 4);
  for (;;) {
    // Longest first: a long strand absorbs the shorter ones that lie along it.
    std::stable_sort(strands.begin(), strands.end(), [](const Polyline& a, const Polyline& b) { return a.size() > b.size(); });
    // A hash grid of the kept strands' vertices.
    struct Entry {
      std::uint32_t strand, vertex;
    };
    std::unordered_map<std::uint64_t, std::vector<Entry>> grid;
    auto cell = [&](const Vec3& p, int dx, int dy, int dz) {
      const std::int64_t x = std::int64_t(std::floor(p[0] / radius)) + dx, y = std::int64_t(std::floor(p[1] / radius)) + dy, z = std::int64_t(std::floor(p[2] / radius)) + dz;
      return (std::uint64_t(x & 0x1FFFFF) << 42) | (std::uint64_t(y & 0x1FFFFF) << 21) | std::uint64_t(z & 0x1FFFFF);
    };
    std::vector<Polyline> kept;
    for (Polyline& line : strands) {
      // Which vertices of `line` overlap a kept strand in the same direction, and which strand.
      std::vector<int> owner(line.size(), -1);
      std::unordered_map<int, int> votes;
      for (std::size_t i = 0; i < line.size(); ++i) {
        const Vec3 t = Tangent(line, i);
        double best = radius;
        for (int dx = -1; dx <= 1; ++dx)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
              const auto it = grid.find(cell(line[i], dx, dy, dz));
              if (it == grid.end()) continue;
              for (const Entry& e : it->second) {
                const Polyline& other = kept[e.strand];
                const double d = Distance(other[e.vertex], line[i]);
                if (d < best && Dot(Tangent(other, e.vertex), t) > cos_same) best = d, owner[i] = int(e.strand);
              }
            }
        if (owner[i] >= 0) ++votes[owner[i]];
      }
      int host = -1, host_votes = 0;
      for (const auto& [s, v] : votes)
        if (v > host_votes || (v == host_votes && s < host)) host = s, host_votes = v;
      const std::size_t overlap = std::size_t(std::count_if(owner.begin(), owner.end(), [](int o) { return o >= 0; }));
      if (host >= 0 && double(overlap) >= options.absorb_fraction * double(line.size())) {
        // Combined: the parts of `line` beyond the host's ends extend it.
        Polyline& h = kept[std::size_t(host)];
        std::size_t first = 0, last = line.size();
        while (first < line.size() && owner[first] != host) ++first;
        while (last > first && owner[last - 1] != host) --last;
        const bool at_root = first > 0 && Distance(line[first], h.front()) < 2 * radius;
        const bool at_tip = last < line.size() && Distance(line[last - 1], h.back()) < 2 * radius;
        if (at_tip) {
          for (std::size_t i = last; i < line.size(); ++i) h.push_back(line[i]), grid[cell(line[i], 0, 0, 0)].push_back({std::uint32_t(host), std::uint32_t(h.size() - 1)});
        }
        if (at_root) {
          // Prepending renumbers the host's vertices: rebuild its grid entries.
          Polyline extended(line.begin(), line.begin() + std::ptrdiff_t(first));
          extended.insert(extended.end(), h.begin(), h.end());
          for (auto& [key, entries] : grid) std::erase_if(entries, [&](const Entry& e) { return e.strand == std::uint32_t(host); });
          h = std::move(extended);
          for (std::size_t i = 0; i < h.size(); ++i) grid[cell(h[i], 0, 0, 0)].push_back({std::uint32_t(host), std::uint32_t(i)});
        }
        continue;
      }
      for (std::size_t i = 0; i < line.size(); ++i) grid[cell(line[i], 0, 0, 0)].push_back({std::uint32_t(kept.size()), std::uint32_t(i)});
      kept.push_back(std::move(line));
    }
    strands = std::move(kept);
    if (int(strands.size()) <= options.target_strands || radius * options.merge_growth > options.max_merge_distance) break;
    radius *= options.merge_growth;
  }
  std::stable_sort(strands.begin(), strands.end(), [](const Polyline& a, const Polyline& b) { return Length(a) > Length(b); });
  if (int(strands.size()) > options.target_strands) strands.resize(std::size_t(options.target_strands));
  HairModel model;
  for (const Polyline& line : strands) {
    const Polyline sampled = Resample(line, options.output_spacing);
    if (sampled.size() < 2) continue;
    for (const Vec3& p : sampled) model.points.insert(model.points.end(), {float(p[0]), float(p[1]), float(p[2])});
    model.strand_offsets.push_back(std::uint32_t(model.num_points()));
  }
  return model;
}

}  // namespace hair
