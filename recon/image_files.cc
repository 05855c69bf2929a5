#include "recon/image_files.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <vector>

#include "formats/errors.h"
#include "formats/file_io.h"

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

}  // namespace hair
