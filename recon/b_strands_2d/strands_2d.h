// 2D strands traced on an orientation map (the paper, section B, after Chai et al. 2012): from
// seeds of high confidence, step along the local orientation in both directions while the pixel
// is hair and the orientation turns smoothly; a few low-confidence steps are bridged by keeping
// the heading. Pixels a strand passes are taken, so strands do not retrace each other.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "recon/b_strands_2d/orientation_map.h"

namespace hair {

struct Strand2dOptions {
  double seed_spacing = 4;        // Pixels between seed candidates.
  double seed_confidence = 0.35;  // A seed's least confidence.
  double step = 1.0;              // Pixels.
  double min_confidence = 0.15;   // Below it a step is unhealthy.
  int max_unhealthy = 6;          // Consecutive unhealthy steps before the strand ends.
  double max_turn = 25;           // Degrees between consecutive headings.
  double min_length = 20;         // Pixels; shorter strands are dropped.
  double occupancy_radius = 1.5;  // Pixels marked taken around a strand.
  double hair_threshold = 0.5;    // Hair probability.

  void Check() const;
};

using Strand2d = std::vector<cv::Point2f>;

/// `hair` CV_32F probability of the map's size. Strands in pixels, one point per step.
std::vector<Strand2d> TraceStrands2d(const OrientationMap& map, const cv::Mat& hair, const Strand2dOptions& options);

/// `image` with the strands drawn over it, each in its own colour.
cv::Mat StrandsPicture(const cv::Mat& image, const std::vector<Strand2d>& strands);

}  // namespace hair
