#include "formats/image_files.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <initializer_list>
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

cv::Mat DecodePhotoBytes(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  const auto starts = [&](std::initializer_list<std::uint8_t> magic) {
    return bytes.size() >= magic.size() && std::equal(magic.begin(), magic.end(), bytes.begin());
  };
  const bool jpeg = starts({0xFF, 0xD8, 0xFF}), png = starts({0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'});
  const bool bmp = starts({'B', 'M'}), tiff = starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42});
  const bool webp = bytes.size() >= 12 && starts({'R', 'I', 'F', 'F'}) && std::equal(bytes.begin() + 8, bytes.begin() + 12, "WEBP");
  if (!(jpeg || png || bmp || tiff || webp)) {
    ThrowFormatErrorAt(name, 0, "not a photo: expected the signature of a JPEG, PNG, BMP, TIFF or WebP file");
  }
  if (jpeg) {
    // The end-of-image marker, allowing for padding after it.
    std::size_t end = bytes.size();
    while (end > 2 && bytes[end - 1] == 0) --end;
    if (end < 4 || bytes[end - 2] != 0xFF || bytes[end - 1] != 0xD9) {
      ThrowFormatErrorAt(name, bytes.size(), "truncated JPEG: expected the end-of-image marker FF D9 at its end");
    }
  }
  if (png) {
    static constexpr char kEnd[] = "IEND";
    if (std::search(bytes.begin(), bytes.end(), kEnd, kEnd + 4) == bytes.end()) {
      ThrowFormatErrorAt(name, bytes.size(), "truncated PNG: expected its IEND chunk");
    }
  }
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    ThrowFormatErrorAt(name, 0, std::string("OpenCV could not decode the image (") + e.what() + ")");
  }
  if (image.empty()) ThrowFormatErrorAt(name, 0, "OpenCV could not decode the image (corrupt data after a valid signature)");
  return image;
}

cv::Mat DecodePhoto(const std::filesystem::path& path) { return DecodePhotoBytes(ReadFileBytes(path), path.string()); }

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
