#include "recon/b_strands_2d/orientation_map.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "base/errors.h"

namespace hair {

void OrientationOptions::Check() const {
  if (orientations < 4 || orientations > 180) throw ValueError("orientation: the filter count must be in [4, 180]");
  if (!(sigma > 0.3 && sigma < 20)) throw ValueError("orientation: sigma must be in (0.3, 20) pixels");
  if (!(aspect > 0.1 && aspect <= 4)) throw ValueError("orientation: the aspect must be in (0.1, 4]");
  if (!(wavelength >= 2 && wavelength < 60)) throw ValueError("orientation: the wavelength must be in [2, 60) pixels");
  if (kernel_size < 3 || kernel_size > 99 || kernel_size % 2 == 0) throw ValueError("orientation: the kernel size must be odd, in [3, 99]");
  if (!(response_smoothing >= 0 && response_smoothing < 20)) throw ValueError("orientation: the response smoothing must be in [0, 20) pixels");
}

nlohmann::json OrientationOptions::ToJson() const {
  return {{"filters", orientations}, {"sigma", sigma},           {"aspect", aspect},
          {"wavelength", wavelength}, {"kernel_size", kernel_size}, {"response_smoothing", response_smoothing}};
}

double OrientationDifference(double a, double b) {
  double d = std::fmod(std::abs(a - b), std::numbers::pi);
  return d > std::numbers::pi / 2 ? std::numbers::pi - d : d;
}

OrientationMap ComputeOrientationMap(const cv::Mat& image, const OrientationOptions& options) {
  options.Check();
  if (image.empty()) throw ValueError("orientation: empty image");
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else grey = image;
  grey.convertTo(grey, CV_32F, 1.0 / 255);

  const int n = options.orientations;
  OrientationMap map;
  map.theta = cv::Mat::zeros(grey.size(), CV_32F);
  map.confidence = cv::Mat::zeros(grey.size(), CV_32F);
  cv::Mat best = cv::Mat::zeros(grey.size(), CV_32F), sum = cv::Mat::zeros(grey.size(), CV_32F);
  std::vector<cv::Mat> responses(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double strand = std::numbers::pi * k / n;
    // OpenCV's Gabor varies along its theta: stripes parallel to a strand at angle `strand` need
    // theta = strand + pi/2. Even (cosine) kernel, zero mean so flat regions give nothing.
    cv::Mat kernel = cv::getGaborKernel(cv::Size(options.kernel_size, options.kernel_size), options.sigma, strand + std::numbers::pi / 2, options.wavelength,
                                        options.aspect, 0, CV_32F);
    kernel -= cv::mean(kernel)[0];
    cv::Mat response;
    cv::filter2D(grey, response, CV_32F, kernel);
    response = cv::abs(response);
    if (options.response_smoothing > 0) cv::GaussianBlur(response, response, cv::Size(), options.response_smoothing);
    responses[std::size_t(k)] = response;
    sum += response;
  }
  cv::Mat arg = cv::Mat::zeros(grey.size(), CV_32S);
  for (int k = 0; k < n; ++k) {
    const cv::Mat& r = responses[std::size_t(k)];
    for (int y = 0; y < r.rows; ++y) {
      const float* rv = r.ptr<float>(y);
      float* bv = best.ptr<float>(y);
      int* av = arg.ptr<int>(y);
      for (int x = 0; x < r.cols; ++x) {
        if (rv[x] > bv[x]) bv[x] = rv[x], av[x] = k;
      }
    }
  }
  // Confidence: the peak's rise over the mean response, relative to the peak, damped where the
  // peak itself is weak (flat or noisy regions).
  std::vector<float> peaks(best.begin<float>(), best.end<float>());
  std::nth_element(peaks.begin(), peaks.begin() + std::ptrdiff_t(peaks.size() * 99 / 100), peaks.end());
  const float strong = std::max(1e-6f, peaks[peaks.size() * 99 / 100]);
  // 0.02: a faint texture (grey levels in [0, 1]) is not an orientation.
  const float damping = std::max(0.05f * strong, 0.02f);
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      const float peak = best.at<float>(y, x), mean = sum.at<float>(y, x) / float(n);
      map.theta.at<float>(y, x) = float(std::numbers::pi * arg.at<int>(y, x) / n);
      map.confidence.at<float>(y, x) = std::clamp((peak - mean) / (peak + damping), 0.0f, 1.0f);
    }
  }
  return map;
}

cv::Mat OrientationPicture(const OrientationMap& map, const cv::Mat& mask) {
  cv::Mat hsv(map.theta.size(), CV_8UC3);
  for (int y = 0; y < hsv.rows; ++y) {
    for (int x = 0; x < hsv.cols; ++x) {
      const bool inside = mask.empty() || mask.at<std::uint8_t>(y, x) > 0;
      const float c = inside ? map.confidence.at<float>(y, x) : 0.0f;
      hsv.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(map.theta.at<float>(y, x) / std::numbers::pi * 180), 230,
                                          cv::saturate_cast<std::uint8_t>(255 * std::min(1.0f, 0.25f + c)) * (inside ? 1 : 0));
    }
  }
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

}  // namespace hair
