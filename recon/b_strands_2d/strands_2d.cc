#include "recon/b_strands_2d/strands_2d.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "base/errors.h"

namespace hair {

void Strand2dOptions::Check() const {
  if (!(seed_spacing >= 1 && seed_spacing < 100)) throw ValueError("strands 2d: the seed spacing must be in [1, 100) pixels");
  if (!(step > 0.1 && step <= 10)) throw ValueError("strands 2d: the step must be in (0.1, 10] pixels");
  if (!(min_confidence >= 0 && min_confidence <= seed_confidence && seed_confidence <= 1)) throw ValueError("strands 2d: need 0 <= min confidence <= seed confidence <= 1");
  if (max_unhealthy < 0) throw ValueError("strands 2d: the unhealthy step count must not be negative");
  if (!(max_turn > 0 && max_turn < 90)) throw ValueError("strands 2d: the turn limit must be in (0, 90) degrees");
  if (!(min_length >= 0) || !(occupancy_radius >= 0) || !(hair_threshold >= 0 && hair_threshold < 1)) throw ValueError("strands 2d: bad length, radius or hair threshold");
}

namespace {

// One direction from the seed; returns the points after the seed.
Strand2d Trace(const OrientationMap& map, const cv::Mat& hair, const cv::Mat& taken, cv::Point2f p, cv::Point2f heading, const Strand2dOptions& o) {
  Strand2d out;
  const double cos_turn = std::cos(o.max_turn * std::numbers::pi / 180);
  int unhealthy = 0;
  const int max_steps = 4 * (map.theta.cols + map.theta.rows);
  for (int s = 0; s < max_steps; ++s) {
    const cv::Point2f next = p + heading * float(o.step);
    const int x = int(std::lround(next.x)), y = int(std::lround(next.y));
    if (x < 0 || y < 0 || x >= map.theta.cols || y >= map.theta.rows) break;
    if (hair.at<float>(y, x) < o.hair_threshold || taken.at<std::uint8_t>(y, x)) break;
    const float confidence = map.confidence.at<float>(y, x);
    cv::Point2f direction = heading;
    if (confidence >= o.min_confidence) {
      const float theta = map.theta.at<float>(y, x);
      direction = cv::Point2f(std::cos(theta), std::sin(theta));
      if (direction.dot(heading) < 0) direction = -direction;
      if (direction.dot(heading) < cos_turn) break;
      unhealthy = 0;
    } else if (++unhealthy > o.max_unhealthy) {
      break;
    }
    p = next, heading = direction;
    out.push_back(p);
  }
  // Trailing unhealthy steps are guesses.
  out.resize(out.size() - std::min<std::size_t>(out.size(), std::size_t(unhealthy)));
  return out;
}

}  // namespace

std::vector<Strand2d> TraceStrands2d(const OrientationMap& map, const cv::Mat& hair, const Strand2dOptions& options) {
  options.Check();
  CV_Assert(hair.size() == map.theta.size() && hair.type() == CV_32F);
  struct Seed {
    float confidence;
    cv::Point p;
  };
  std::vector<Seed> seeds;
  const int spacing = std::max(1, int(std::lround(options.seed_spacing)));
  for (int y = spacing / 2; y < hair.rows; y += spacing) {
    for (int x = spacing / 2; x < hair.cols; x += spacing) {
      const float c = map.confidence.at<float>(y, x);
      if (hair.at<float>(y, x) >= options.hair_threshold && c >= options.seed_confidence) seeds.push_back({c, {x, y}});
    }
  }
  std::stable_sort(seeds.begin(), seeds.end(), [](const Seed& a, const Seed& b) { return a.confidence > b.confidence; });
  cv::Mat taken = cv::Mat::zeros(hair.size(), CV_8U);
  const int radius = std::max(0, int(std::lround(options.occupancy_radius)));
  std::vector<Strand2d> strands;
  for (const Seed& seed : seeds) {
    if (taken.at<std::uint8_t>(seed.p)) continue;
    const float theta = map.theta.at<float>(seed.p);
    const cv::Point2f heading(std::cos(theta), std::sin(theta)), start(float(seed.p.x), float(seed.p.y));
    Strand2d forward = Trace(map, hair, taken, start, heading, options), backward = Trace(map, hair, taken, start, -heading, options);
    Strand2d strand(backward.rbegin(), backward.rend());
    strand.push_back(start);
    strand.insert(strand.end(), forward.begin(), forward.end());
    if (double(strand.size() - 1) * options.step < options.min_length) continue;
    for (const cv::Point2f& p : strand) cv::circle(taken, cv::Point(int(std::lround(p.x)), int(std::lround(p.y))), radius, cv::Scalar(255), cv::FILLED);
    strands.push_back(std::move(strand));
  }
  return strands;
}

cv::Mat StrandsPicture(const cv::Mat& image, const std::vector<Strand2d>& strands) {
  cv::Mat picture = image.clone() * 0.4;
  for (std::size_t s = 0; s < strands.size(); ++s) {
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(int(s * 47 % 180), 200, 255)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    std::vector<cv::Point> line;
    for (const cv::Point2f& p : strands[s]) line.push_back(cv::Point(int(std::lround(p.x * 4)), int(std::lround(p.y * 4))));
    cv::polylines(picture, line, false, cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_AA, 2);
  }
  return picture;
}

}  // namespace hair
