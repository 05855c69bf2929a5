#include "recon/a_head_shape/segmentation_network.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "base/errors.h"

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

void ReproducibleGrabCut(const cv::Mat& image, cv::Mat& seeds, int iterations) {
  cv::theRNG().state = 0x9e3779b97f4a7c15ull;
  cv::Mat background, foreground;
  cv::grabCut(image, seeds, cv::Rect(), background, foreground, iterations, cv::GC_INIT_WITH_MASK);
}

}  // namespace hair
