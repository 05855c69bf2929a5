#include "formats/image_files.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {

std::string NumberedPngName(const char* stem, long index) {
  char name[64];
  std::snprintf(name, sizeof name, "%s-%05ld.png", stem, index);
  return name;
}

void WritePngAtomically(const cv::Mat& image, const std::filesystem::path& path) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw IoError(path.string() + ": OpenCV could not encode the image as PNG");
  WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat ReadImageFile(const std::filesystem::path& path, int flags) {
  cv::Mat image = cv::imread(path.string(), flags);
  if (image.empty()) throw IoError(path.string() + ": cannot read the image");
  return image;
}

cv::Mat DepthToPng16(const cv::Mat& depth) {
  CV_Assert(depth.type() == CV_32F);
  cv::Mat png(depth.size(), CV_16U);
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) png.at<std::uint16_t>(y, x) = cv::saturate_cast<std::uint16_t>(std::lround(depth.at<float>(y, x) * 1e4));
  }
  return png;
}

cv::Mat DepthFromPng16(const cv::Mat& png) {
  if (png.type() != CV_16U) throw FormatError("depth: expected a 16-bit single-channel image");
  cv::Mat depth;
  png.convertTo(depth, CV_32F, 1e-4);
  return depth;
}

}  // namespace hair
