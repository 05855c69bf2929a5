#include "recon/d_hair_strands/hair_silhouette.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "base/errors.h"
#include "base/timer.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/person_mask.h"

namespace hair {

namespace {

// Every pixel of every strand segment that camera `c` sees inside its frame (`size`), in drawing
// order: visit(pixel, i, count, from, to), the pixel the i-th of the `count` on the segment's part
// inside the frame, `from` and `to` its ends' projections (x, y, camera depth). Vertices behind the
// camera are skipped: the segment joins the vertices either side.
template <class Visit>
void ForEachStrandPixel(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Size& size, Visit&& visit) {
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    std::array<double, 3> previous{};
    cv::Point previous_pixel;
    bool have_previous = false;
    for (std::uint32_t v = model.strand_offsets[s]; v < model.strand_offsets[s + 1]; ++v) {
      const auto p = rig.Project(c, {model.points[3 * v], model.points[3 * v + 1], model.points[3 * v + 2]});
      if (p[2] <= 0) continue;
      const cv::Point pixel(int(std::lround(p[0])), int(std::lround(p[1])));
      if (have_previous) {
        // The iterator clips the segment to the frame itself (count 0 where it misses it).
        cv::LineIterator it(size, previous_pixel, pixel, 8);
        const int count = it.count;
        for (int i = 0; i < count; ++i, ++it) visit(it.pos(), i, count, previous, p);
      }
      previous = p, previous_pixel = pixel, have_previous = true;
    }
  }
}

// std::hypot(dx, dy) of whole pixel offsets, from a table where they are near (a segment's
// pixels lie near its first): the same to the bit, without hypot's cost on every pixel.
double PixelDistance(double dx, double dy) {
  constexpr int kNear = 64;
  static const std::vector<double> table = [] {
    std::vector<double> t(std::size_t(kNear * kNear));
    for (int y = 0; y < kNear; ++y)
      for (int x = 0; x < kNear; ++x) t[std::size_t(y * kNear + x)] = std::hypot(double(x), double(y));
    return t;
  }();
  const double x = std::abs(dx), y = std::abs(dy);
  return x < kNear && y < kNear ? table[std::size_t(int(y) * kNear + int(x))] : std::hypot(dx, dy);
}

// A mask's set pixels: a CV_32F probability above 0.5, an 8-bit mask above 127.
cv::Mat AboveHalfItsRange(const cv::Mat& m) { return m.depth() == CV_32F ? cv::Mat(m > 0.5f) : cv::Mat(m > 127); }

void CheckHeadDepth(const cv::Mat& head_depth, const CameraIntrinsics& in, const char* what) {
  if (!head_depth.empty() && (head_depth.type() != CV_32F || head_depth.rows != in.height || head_depth.cols != in.width))
    throw ValueError(std::string(what) + ": the head's depth must be CV_32F of the frame's size (" + std::to_string(in.width) + " x " + std::to_string(in.height) + ")");
}

}  // namespace

cv::Mat DrawStrandLines(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth) {
  const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames.at(c));
  CheckHeadDepth(head_depth, in, "strand lines");
  cv::Mat mask = cv::Mat::zeros(in.height, in.width, CV_8U);
  const bool occluding = !head_depth.empty();
  ForEachStrandPixel(model, rig, c, mask.size(), [&](const cv::Point& q, int i, int count, const std::array<double, 3>& from, const std::array<double, 3>& to) {
    if (occluding) {
      const float head = head_depth.at<float>(q);
      if (head > 0 && from[2] + (count > 1 ? double(i) / double(count - 1) : 0.0) * (to[2] - from[2]) >= head) return;
    }
    mask.at<std::uint8_t>(q) = 255;
  });
  return mask;
}

cv::Mat DrawStrandOrientation(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth) {
  const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames.at(c));
  CheckHeadDepth(head_depth, in, "strand orientation");
  cv::Mat theta(in.height, in.width, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  cv::Mat nearest(in.height, in.width, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  // The segment's direction from the unrounded projections, undirected, in [0, pi), and its
  // rounded ends: once per segment (its first pixel comes first), not per pixel.
  double angle = 0, ax = 0, ay = 0, length = 0;
  const bool occluding = !head_depth.empty();
  ForEachStrandPixel(model, rig, c, theta.size(), [&](const cv::Point& q, int i, int, const std::array<double, 3>& from, const std::array<double, 3>& to) {
    if (i == 0) {
      angle = std::atan2(to[1] - from[1], to[0] - from[0]);
      if (angle < 0) angle += std::numbers::pi;
      if (angle >= std::numbers::pi) angle -= std::numbers::pi;
      ax = std::lround(from[0]), ay = std::lround(from[1]);
      length = std::hypot(std::lround(to[0]) - ax, std::lround(to[1]) - ay);
    }
    // The depth at the pixel by where it lies between the segment's rounded ends.
    const double t = length > 0 ? std::clamp(PixelDistance(q.x - ax, q.y - ay) / length, 0.0, 1.0) : 0.0;
    const double z = from[2] + t * (to[2] - from[2]);
    if (occluding) {
      const float head = head_depth.at<float>(q);
      if (head > 0 && z >= head) return;
    }
    if (z < nearest.at<float>(q)) nearest.at<float>(q) = float(z), theta.at<float>(q) = float(angle);
  });
  return theta;
}

std::vector<double> HairOrientationAgreements(const HairModel& model, const CameraRig& rig, const std::vector<OrientationMap>& orientation, const std::vector<cv::Mat>& masks,
                                              const std::vector<cv::Mat>& head_depths, const std::vector<std::size_t>& cameras, double min_confidence,
                                              const std::vector<cv::Mat>& ignored) {
  if (orientation.size() != rig.frames.size() || masks.size() != rig.frames.size() || (!head_depths.empty() && head_depths.size() != rig.frames.size()) ||
      (!ignored.empty() && ignored.size() != rig.frames.size()))
    throw ValueError("hair orientation agreement: one orientation map and one mask (and one head depth and one ignored mask, if any) per camera is needed");
  std::vector<double> agreements;
  for (std::size_t c : cameras) {
    const OrientationMap& map = orientation.at(c);
    const cv::Mat& m = masks.at(c);
    if (map.theta.size() != m.size() || map.confidence.size() != m.size() || map.theta.type() != CV_32F || map.confidence.type() != CV_32F)
      throw ValueError("hair orientation agreement: camera " + std::to_string(c) + "'s orientation map is not CV_32F of its mask's size");
    const cv::Mat hair = AboveHalfItsRange(m);
    if (!ignored.empty() && !ignored[c].empty() && (ignored[c].size() != m.size() || ignored[c].type() != CV_8U))
      throw ValueError("hair orientation agreement: camera " + std::to_string(c) + "'s ignored mask is not CV_8U of its mask's size");
    const cv::Mat strands = DrawStrandOrientation(model, rig, c, head_depths.empty() ? cv::Mat() : head_depths[c]);
    double sum = 0;
    std::size_t pixels = 0;
    const bool ignoring = !ignored.empty() && !ignored[c].empty();
    for (int y = 0; y < m.rows; ++y) {
      const float* drawn_row = strands.ptr<float>(y);
      const std::uint8_t* hair_row = hair.ptr<std::uint8_t>(y);
      const float* confidence_row = map.confidence.ptr<float>(y);
      const float* theta_row = map.theta.ptr<float>(y);
      const std::uint8_t* ignored_row = ignoring ? ignored[c].ptr<std::uint8_t>(y) : nullptr;
      for (int x = 0; x < m.cols; ++x) {
        const float drawn = drawn_row[x];
        if (std::isnan(drawn) || !hair_row[x] || confidence_row[x] < min_confidence) continue;
        if (ignoring && ignored_row[x]) continue;
        sum += std::cos(2.0 * (double(drawn) - double(theta_row[x])));
        ++pixels;
      }
    }
    agreements.push_back(pixels ? sum / double(pixels) : 0.0);
  }
  return agreements;
}

std::vector<cv::Mat> HeadDepths(const CameraRig& rig, const TriangleMesh& head) { return RenderMeshDepths(rig, head); }

std::vector<double> HairMaskAgreements(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                                       const std::vector<std::size_t>& cameras, const std::vector<cv::Mat>& ignored) {
  if (masks.size() != rig.frames.size() || (!head_depths.empty() && head_depths.size() != rig.frames.size()) || (!ignored.empty() && ignored.size() != rig.frames.size()))
    throw ValueError("hair mask agreement: one mask (and one head depth and one ignored mask, if any) per camera is needed");
  std::vector<double> agreements;
  for (std::size_t c : cameras) {
    const cv::Mat& m = masks.at(c);
    cv::Mat hair = AboveHalfItsRange(m);
    cv::Mat lines = DrawStrandLines(model, rig, c, head_depths.empty() ? cv::Mat() : head_depths[c]);
    if (!ignored.empty() && !ignored[c].empty()) {
      if (ignored[c].size() != hair.size() || ignored[c].type() != CV_8U) throw ValueError("hair mask agreement: camera " + std::to_string(c) + "'s ignored mask is not CV_8U of its mask's size");
      hair.setTo(0, ignored[c]);
      lines.setTo(0, ignored[c]);
    }
    agreements.push_back(MaskIoU(lines, hair));
  }
  return agreements;
}

double HairMaskAgreement(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                         const std::vector<std::size_t>& cameras) {
  const std::vector<double> agreements = HairMaskAgreements(model, rig, masks, head_depths, cameras);
  double sum = 0;
  for (double a : agreements) sum += a;
  return agreements.empty() ? 0 : sum / double(agreements.size());
}

void StrandTrimOptions::Check() const {
  if (!(off_fraction > 0 && off_fraction <= 1)) throw ValueError("trimming: the fraction of frames that put a vertex off the hair must be in (0, 1]");
  if (tolerance_pixels < 0 || tolerance_pixels > 100) throw ValueError("trimming: the masks' tolerance must be in [0, 100] pixels");
  if (!(min_length >= 0 && min_length < 1)) throw ValueError("trimming: the shortest strand kept must be in [0, 1) metres");
}

nlohmann::json StrandTrimOptions::ToJson() const {
  return {{"enabled", enabled},
          {"off_fraction", off_fraction},
          {"tolerance_pixels", tolerance_pixels},
          {"min_length_m", min_length},
          {"bare_head_is_off", bare_head_is_off}};
}

cv::Mat PersonLessBareHead(const cv::Mat& person, const cv::Mat& head_depth, const cv::Mat& hair, const cv::Mat& covered) {
  if (person.type() != CV_8U || head_depth.type() != CV_32F || head_depth.size() != person.size() || hair.size() != person.size() ||
      (!covered.empty() && covered.size() != person.size()))
    throw ValueError("the bare head: the person mask (CV_8U), the head's depth (CV_32F), the hair and what is covered must be of one size");
  cv::Mat seen_as_hair = AboveHalfItsRange(hair);
  if (!covered.empty()) seen_as_hair |= AboveHalfItsRange(covered);
  const cv::Mat bare_head = (head_depth > 0.0f) & ~seen_as_hair;
  cv::Mat out = person.clone();
  out.setTo(0, bare_head);
  return out;
}

namespace {

double Distance(const float* a, const float* b) {
  return std::sqrt(double(a[0] - b[0]) * (a[0] - b[0]) + double(a[1] - b[1]) * (a[1] - b[1]) + double(a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

HairModel TrimStrandsToMasks(const HairModel& hair, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                                 const std::vector<std::size_t>& cameras, const StrandTrimOptions& options, StrandTrimReport* report) {
  options.Check();
  const Stopwatch clock;
  if (masks.size() != rig.frames.size() || (!head_depths.empty() && head_depths.size() != rig.frames.size()))
    throw ValueError("trimming: one mask (and one head depth, if any) per camera is needed");
  // Each camera's hair, grown by the tolerance.
  std::vector<cv::Mat> hair_masks(rig.frames.size());
  const cv::Mat grow = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * options.tolerance_pixels + 1, 2 * options.tolerance_pixels + 1));
  for (std::size_t c : cameras) {
    const cv::Mat& m = masks.at(c);
    const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames.at(c));
    if (m.rows != in.height || m.cols != in.width) throw ValueError("trimming: camera " + std::to_string(c) + "'s mask is not of its frame's size");
    cv::Mat binary = AboveHalfItsRange(m);
    if (options.tolerance_pixels > 0) cv::dilate(binary, binary, grow);
    hair_masks[c] = binary;
  }
  const std::size_t strands = hair.num_strands();
  // Per strand: how many of its vertices it keeps (0: removed).
  std::vector<std::uint32_t> keep(strands, 0);
  tbb::parallel_for(std::size_t(0), strands, [&](std::size_t s) {
    const std::uint32_t begin = hair.strand_begin(s), size = hair.strand_size(s);
    std::uint32_t kept = 1;  // The root stays: it is where the scalp is, seen or not.
    for (std::uint32_t i = 1; i < size; ++i) {
      const float* p = hair.point(begin + i);
      int seen = 0, off = 0;
      for (std::size_t c : cameras) {
        const auto q = rig.Project(c, {p[0], p[1], p[2]});
        if (q[2] <= 0) continue;
        const int x = int(std::lround(q[0])), y = int(std::lround(q[1]));
        const cv::Mat& m = hair_masks[c];
        if (x < 0 || y < 0 || x >= m.cols || y >= m.rows) continue;
        if (!head_depths.empty() && !head_depths[c].empty()) {
          const float head = head_depths[c].at<float>(y, x);
          if (head > 0 && q[2] >= head) continue;  // Behind the head: this frame cannot tell.
        }
        ++seen;
        off += m.at<std::uint8_t>(y, x) == 0;
      }
      if (seen == 0 || double(off) < options.off_fraction * double(seen)) kept = i + 1;
    }
    double length = 0;
    for (std::uint32_t i = 1; i < kept; ++i) length += Distance(hair.point(begin + i - 1), hair.point(begin + i));
    keep[s] = kept >= 2 && length >= options.min_length ? kept : 0;
  });

  HairModel out;
  out.defaults = hair.defaults;
  StrandTrimReport local;
  local.strands = strands;
  double before = 0, after = 0;
  // The per-vertex attributes that travel with the points.
  const std::pair<const std::vector<float>*, std::vector<float>*> attributes[] = {
      {&hair.colors, &out.colors}, {&hair.thickness, &out.thickness}, {&hair.transparency, &out.transparency}};
  const int widths[] = {3, 1, 1};
  for (std::size_t s = 0; s < strands; ++s) {
    const std::uint32_t begin = hair.strand_begin(s), size = hair.strand_size(s);
    std::vector<double> at(size, 0.0);  // Arc length at each vertex.
    for (std::uint32_t i = 1; i < size; ++i) at[i] = at[i - 1] + Distance(hair.point(begin + i - 1), hair.point(begin + i));
    if (size > 0) before += at.back();
    const std::uint32_t kept = keep[s];
    if (kept == 0) {
      ++local.removed;
      continue;
    }
    after += at[kept - 1];
    if (kept == size) {  // Not trimmed: the strand as it was, vertex for vertex.
      out.points.insert(out.points.end(), hair.point(begin), hair.point(begin) + 3 * std::size_t(size));
      for (int j = 0; j < 3; ++j) {
        const std::vector<float>& in = *attributes[j].first;
        const std::size_t w = std::size_t(widths[j]);
        if (!in.empty()) attributes[j].second->insert(attributes[j].second->end(), in.begin() + std::ptrdiff_t(w * begin), in.begin() + std::ptrdiff_t(w * (begin + size)));
      }
    } else {
      ++local.trimmed;
      // `size` vertices evenly along the first `kept`: vertex k at arc length at[kept - 1] * k / (size - 1).
      std::uint32_t segment = 0;
      for (std::uint32_t k = 0; k < size; ++k) {
        const double target = at[kept - 1] * double(k) / double(size - 1);
        while (segment + 2 < kept && at[segment + 1] < target) ++segment;
        const double span = at[segment + 1] - at[segment];
        const double t = span > 0 ? std::clamp((target - at[segment]) / span, 0.0, 1.0) : 0.0;
        const std::size_t a = begin + segment, b = a + 1;
        for (std::size_t d = 0; d < 3; ++d) out.points.push_back(float(hair.points[3 * a + d] + t * (hair.points[3 * b + d] - hair.points[3 * a + d])));
        for (int j = 0; j < 3; ++j) {
          const std::vector<float>& in = *attributes[j].first;
          const std::size_t w = std::size_t(widths[j]);
          for (std::size_t d = 0; d < w && !in.empty(); ++d) attributes[j].second->push_back(float(in[w * a + d] + t * (in[w * b + d] - in[w * a + d])));
        }
      }
    }
    out.strand_offsets.push_back(std::uint32_t(out.num_points()));
  }
  local.mean_length_before = strands ? before / double(strands) : 0;
  local.mean_length_after = strands > local.removed ? after / double(strands - local.removed) : 0;
  local.seconds = clock.Seconds();
  if (report) *report = local;
  return out;
}

}  // namespace hair
