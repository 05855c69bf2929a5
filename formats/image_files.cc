#include "formats/image_files.h"

#include <cstring>
#include <cstdlib>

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

namespace {

// The width and height a JPEG's frame header (SOF0 to SOF15, not DHT, JPG or DAC) or a PNG's
// IHDR or a BMP's header declares; {0, 0} when none is found before the image data.
std::pair<std::uint64_t, std::uint64_t> DeclaredSize(const std::vector<std::uint8_t>& b, bool jpeg, bool png, bool bmp) {
  const auto be16 = [&](std::size_t i) { return std::uint64_t(b[i]) << 8 | b[i + 1]; };
  const auto be32 = [&](std::size_t i) { return be16(i) << 16 | be16(i + 2); };
  if (png && b.size() >= 24) return {be32(16), be32(20)};
  if (bmp && b.size() >= 26) {
    std::int32_t w = 0, h = 0;
    std::memcpy(&w, &b[18], 4);
    std::memcpy(&h, &b[22], 4);
    return {std::uint64_t(std::abs(std::int64_t(w))), std::uint64_t(std::abs(std::int64_t(h)))};
  }
  if (jpeg) {
    std::size_t i = 2;
    while (i + 4 <= b.size()) {
      if (b[i] != 0xFF) {  // Bytes between segments: libjpeg skips to the next marker, and so does this.
        ++i;
        continue;
      }
      const std::uint8_t marker = b[i + 1];
      if (marker == 0xFF) {  // Fill byte.
        ++i;
        continue;
      }
      if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // No length.
        i += 2;
        continue;
      }
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        if (i + 9 > b.size()) return {0, 0};
        return {be16(i + 7), be16(i + 5)};
      }
      if (marker == 0xDA || marker == 0xD9) return {0, 0};  // Image data before any frame header.
      i += 2 + std::size_t(be16(i + 2));
    }
  }
  return {0, 0};
}

}  // namespace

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
  // A header may claim any size: refuse what a photo is not before the decoder allocates it.
  const auto [width, height] = DeclaredSize(bytes, jpeg, png, bmp);
  if (width * height > kMaxPhotoPixels) {
    ThrowFormatErrorAt(name, 0, "the header declares " + std::to_string(width) + " x " + std::to_string(height) + " pixels; expected at most " +
                                    std::to_string(kMaxPhotoPixels / 1'000'000) + " megapixels");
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
