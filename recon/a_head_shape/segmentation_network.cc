#include "recon/a_head_shape/segmentation_network.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"

namespace hair {

cv::dnn::Net ReadSegmentationNetwork(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) throw IoError(path + ": no such network file (expected an ONNX or Caffe model)");
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNet(path);
  } catch (const cv::Exception& e) {
    throw IoError(path + ": OpenCV's dnn module cannot read it as an ONNX or Caffe model (" + e.what() + ")");
  }
  if (net.empty()) throw IoError(path + ": OpenCV's dnn module read an empty network");
  return net;
}

cv::Mat NetworkClassProbability(cv::dnn::Net& net, const cv::Mat& image, int input, int channel, const std::string& name) {
  net.setInput(cv::dnn::blobFromImage(image, 1.0 / 255, cv::Size(input, input), cv::Scalar(), true, false));
  const cv::Mat out = net.forward();
  if (out.dims != 4 || out.size[0] != 1) throw FormatError(name + ": expected an output of 1 x classes x height x width");
  const int classes = out.size[1], h = out.size[2], w = out.size[3];
  cv::Mat probability(h, w, CV_32F);
  if (classes == 1) {
    std::memcpy(probability.data, out.ptr<float>(0, 0), sizeof(float) * std::size_t(h) * std::size_t(w));
    probability = cv::max(cv::min(probability, 1.0), 0.0);
  } else {
    const int c = std::clamp(channel, 0, classes - 1);
    for (int i = 0; i < h * w; ++i) {
      float top = -1e30f;
      for (int k = 0; k < classes; ++k) top = std::max(top, out.ptr<float>(0, k)[i]);
      double total = 0;
      for (int k = 0; k < classes; ++k) total += std::exp(double(out.ptr<float>(0, k)[i] - top));
      probability.ptr<float>()[i] = float(std::exp(double(out.ptr<float>(0, c)[i] - top)) / total);
    }
  }
  cv::Mat resized;
  cv::resize(probability, resized, image.size(), 0, 0, cv::INTER_LINEAR);
  return resized;
}

std::string DefaultHairNetwork() {
  if (const char* path = std::getenv("HAIR_NETWORK"); path && *path) return path;
  return HAIR_DEFAULT_HAIR_NETWORK;
}

std::string NetworkChecksum(const std::string& path) {
  std::error_code error;
  if (path.empty() || !std::filesystem::is_regular_file(path, error)) return "";
  return ChecksumHex(Checksum64(ReadFileBytes(path)));
}

cv::Mat NetworkClassProbabilityMirrored(cv::dnn::Net& net, const cv::Mat& image, int input, int channel, const std::string& name,
                                        bool mirror_average) {
  cv::Mat p = NetworkClassProbability(net, image, input, channel, name);
  if (mirror_average) {
    cv::Mat mirrored, q;
    cv::flip(image, mirrored, 1);
    cv::flip(NetworkClassProbability(net, mirrored, input, channel, name), q, 1);
    p = 0.5 * (p + q);
  }
  return p;
}

cv::Mat PaddedForCrop(const cv::Mat& image, const cv::Rect2d& crop, cv::Rect* inside) {
  const cv::Rect square(int(std::floor(crop.x)), int(std::floor(crop.y)), std::max(1, int(std::lround(crop.width))),
                        std::max(1, int(std::lround(crop.height))));
  const int left = std::max(0, -square.x), top = std::max(0, -square.y);
  const int right = std::max(0, square.br().x - image.cols), bottom = std::max(0, square.br().y - image.rows);
  const bool reflect = left < image.cols && right < image.cols && top < image.rows && bottom < image.rows;
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, top, bottom, left, right, reflect ? cv::BORDER_REFLECT_101 : cv::BORDER_REPLICATE);
  *inside = cv::Rect(square.x + left, square.y + top, square.width, square.height);
  return padded;
}

cv::Mat NetworkClassProbabilityOnCrop(cv::dnn::Net& net, const cv::Mat& image, const cv::Rect2d& crop, int input, int channel,
                                      const std::string& name, bool mirror_average) {
  cv::Rect inside;
  const cv::Mat padded = PaddedForCrop(image, crop, &inside);
  cv::Mat small;
  cv::resize(padded(inside), small, cv::Size(input, input), 0, 0, cv::INTER_AREA);
  const cv::Mat p = NetworkClassProbabilityMirrored(net, small, input, channel, name, mirror_average);
  cv::Mat full(padded.size(), CV_32F, cv::Scalar(0));
  cv::resize(p, full(inside), inside.size(), 0, 0, cv::INTER_LINEAR);
  const int left = inside.x - int(std::floor(crop.x)), top = inside.y - int(std::floor(crop.y));
  return full(cv::Rect(left, top, image.cols, image.rows)).clone();
}

bool CraniumFromFace(const std::vector<cv::Point2f>& landmarks, cv::Point2d* centre, double* radius) {
  constexpr double kCraniumRadiusPerJawWidth = 0.68;  // 0.095 m / 0.14 m on the generic head.
  if (landmarks.size() != 68) return false;
  *radius = kCraniumRadiusPerJawWidth * cv::norm(landmarks[16] - landmarks[0]);
  *centre = {};
  for (int i = 17; i <= 26; ++i) *centre += cv::Point2d(landmarks[std::size_t(i)]) / 10.0;  // The brows: near the cranium's centre.
  return true;
}

cv::Rect2d HeadSquare(cv::Point2d centre, double radius, double half_side, double below) {
  const double half = half_side * radius;
  centre.y += below * radius;
  return {centre.x - half, centre.y - half, 2 * half, 2 * half};
}

void ReproducibleGrabCut(const cv::Mat& image, cv::Mat& seeds, int iterations) {
  cv::theRNG().state = 0x9e3779b97f4a7c15ull;
  cv::Mat background, foreground;
  cv::grabCut(image, seeds, cv::Rect(), background, foreground, iterations, cv::GC_INIT_WITH_MASK);
}

}  // namespace hair
