#include "recon/d_hair_strands/hair_colour.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

#include "base/errors.h"

namespace hair {

void HairColourOptions::Check() const {
  if (!(visibility_tolerance > 0 && visibility_tolerance < 0.2)) throw ValueError("hair colour: the visibility tolerance must be in (0, 0.2) metres");
  if (!(min_hair_probability >= 0 && min_hair_probability <= 1)) throw ValueError("hair colour: the hair probability must be in [0, 1]");
}

namespace {

// sRGB byte to linear [0, 1] (IEC 61966-2-1).
const std::array<float, 256>& SrgbToLinear() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[std::size_t(i)] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table;
}

}  // namespace

HairColourReport ColourHair(HairModel& hair, const CameraRig& rig, const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& hair_probability,
                            const std::vector<int>& used, const std::vector<cv::Mat>& depths, const HairColourOptions& options) {
  options.Check();
  const std::size_t cameras = rig.frames.size();
  if (images.size() != cameras || hair_probability.size() != cameras || used.size() != cameras || depths.size() != cameras)
    throw ValueError("hair colour: one image, hair probability, used flag and depth map per camera is needed");
  for (std::size_t c = 0; c < cameras; ++c) {
    if (!used[c]) continue;
    if (images[c].type() != CV_8UC3 || hair_probability[c].type() != CV_32F || depths[c].type() != CV_32F || images[c].size() != depths[c].size() ||
        images[c].size() != hair_probability[c].size())
      throw ValueError("hair colour: camera " + std::to_string(c) + "'s image, hair probability and depth differ in type or size");
  }
  const std::size_t n = hair.num_points();
  HairColourReport report;
  report.vertices = n;
  std::vector<float> colours(3 * n, 0.0f);
  std::vector<std::uint8_t> seen(n, 0);
  const auto& linear = SrgbToLinear();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const Vec3 p{hair.points[3 * v], hair.points[3 * v + 1], hair.points[3 * v + 2]};
      double sum[3] = {0, 0, 0};
      int frames = 0;
      for (std::size_t c = 0; c < cameras; ++c) {
        if (!used[c]) continue;
        const auto q = rig.Project(c, p);
        const int x = int(std::lround(q[0])), y = int(std::lround(q[1]));
        if (q[2] <= 0 || x < 0 || y < 0 || x >= depths[c].cols || y >= depths[c].rows) continue;
        const float d = depths[c].at<float>(y, x);
        if (d <= 0 || q[2] > d + options.visibility_tolerance || hair_probability[c].at<float>(y, x) < options.min_hair_probability) continue;
        const cv::Vec3b bgr = images[c].at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) sum[k] += linear[bgr[2 - k]];
        ++frames;
      }
      if (frames == 0) continue;
      seen[v] = 1;
      for (int k = 0; k < 3; ++k) colours[3 * v + std::size_t(k)] = float(sum[k] / frames);
    }
  });
  // The unseen take the mean of the seen (summed in vertex order: deterministic).
  double mean[3] = {0, 0, 0};
  for (std::size_t v = 0; v < n; ++v) {
    if (!seen[v]) continue;
    ++report.seen;
    for (int k = 0; k < 3; ++k) mean[k] += colours[3 * v + std::size_t(k)];
  }
  if (report.seen == 0) return report;
  for (int k = 0; k < 3; ++k) report.mean_linear_rgb[std::size_t(k)] = mean[k] / double(report.seen);
  for (std::size_t v = 0; v < n; ++v)
    if (!seen[v])
      for (std::size_t k = 0; k < 3; ++k) colours[3 * v + k] = float(report.mean_linear_rgb[k]);
  hair.colors = std::move(colours);
  return report;
}

}  // namespace hair
