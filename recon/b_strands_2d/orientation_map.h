// 2D orientation maps (the paper, section B; Jakob et al. 2009, Chai et al. 2012): each image is
// filtered with a bank of oriented Gabor filters uniformly sampled in [0, pi); a pixel's
// orientation is the filter with the largest response, its confidence how much that response
// stands out of the others (Paris et al. 2004).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

namespace hair {

struct OrientationOptions {
  int orientations = 32;      // Filters over [0, pi).
  double sigma = 1.5;         // Gaussian envelope, pixels (across the stripes).
  double aspect = 0.75;       // Envelope along the stripes is sigma / aspect.
  double wavelength = 3.0;    // Of the cosine, pixels: strands in a 640 x 480 head video are about a pixel wide.
  int kernel_size = 13;       // Pixels (odd).
  /// Smoothing of the filter responses before the arg max, pixels (0: none): strands in video are
  /// blurred and compressed, so a small neighbourhood votes. (These four were chosen on bench-4
  /// against the true orientation: 25.5 degrees mean error, against 27.6 with sigma 1.8 and
  /// wavelength 4, 30.1 with 3.5 and 8.)
  double response_smoothing = 2.0;

  void Check() const;
  /// Every field: what a stage that computes the maps keys its cache on.
  nlohmann::json ToJson() const;
};

struct OrientationMap {
  cv::Mat theta;       // CV_32F, radians in [0, pi), x right, y down (atan2(dy, dx) of the strand).
  cv::Mat confidence;  // CV_32F in [0, 1]: 0 where no orientation stands out.
};

/// `image` BGR or grey, 8-bit. Computed everywhere (masking is up to the caller).
OrientationMap ComputeOrientationMap(const cv::Mat& image, const OrientationOptions& options);

/// Difference of two undirected orientations, radians in [0, pi/2].
double OrientationDifference(double a, double b);

/// A picture of the map: hue = orientation, value = confidence, black where `mask` is zero
/// (empty mask: everywhere). BGR 8-bit.
cv::Mat OrientationPicture(const OrientationMap& map, const cv::Mat& mask);

}  // namespace hair
