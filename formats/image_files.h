// Image files of scenes and runs: numbered PNG names, atomic PNG writes, reads that fail loudly.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <cstdint>
#include <string>
#include <vector>

namespace hair {

/// "STEM-NNNNN.png".
std::string NumberedPngName(const char* stem, long index);

/// Encodes `image` as PNG and writes it atomically; throws IoError naming `path`.
void WritePngAtomically(const cv::Mat& image, const std::filesystem::path& path);

/// cv::imread with `flags`; throws IoError naming `path` when it cannot be read.
cv::Mat ReadImageFile(const std::filesystem::path& path, int flags);

/// A photo from an untrusted file, 8-bit BGR. OpenCV decodes a truncated JPEG or PNG as far as
/// it goes and fills the rest with grey, so the file is checked first: JPEG must end with its
/// end-of-image marker, PNG must hold its IEND chunk. Throws IoError when the file cannot be
/// read, FormatError (naming the file and what was expected) when it is not a whole JPEG, PNG,
/// BMP, TIFF or WebP image.
cv::Mat DecodePhoto(const std::filesystem::path& path);

/// The largest photo DecodePhoto takes, pixels (a 100-megapixel camera's; 300 MB decoded). A JPEG,
/// PNG or BMP whose header declares more is refused before it is decoded; TIFF and WebP rely on
/// OpenCV's own limit (OPENCV_IO_MAX_IMAGE_PIXELS, 2^30 by default).
inline constexpr std::uint64_t kMaxPhotoPixels = 100'000'000;

/// The same on bytes already read; `name` is what errors call them.
cv::Mat DecodePhotoBytes(const std::vector<std::uint8_t>& bytes, const std::string& name);


/// Depth maps as the renderer's truth stores them: CV_32F metres <-> CV_16U in 0.1 mm (0: none).
cv::Mat DepthToPng16(const cv::Mat& depth);
cv::Mat DepthFromPng16(const cv::Mat& png);

}  // namespace hair
