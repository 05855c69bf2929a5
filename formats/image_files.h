// Image files of scenes and runs: numbered PNG names, atomic PNG writes, reads that fail loudly.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>

namespace hair {

/// "STEM-NNNNN.png".
std::string NumberedPngName(const char* stem, long index);

/// Encodes `image` as PNG and writes it atomically; throws IoError naming `path`.
void WritePngAtomically(const cv::Mat& image, const std::filesystem::path& path);

/// cv::imread with `flags`; throws IoError naming `path` when it cannot be read.
cv::Mat ReadImageFile(const std::filesystem::path& path, int flags);


/// Depth maps as the renderer's truth stores them: CV_32F metres <-> CV_16U in 0.1 mm (0: none).
cv::Mat DepthToPng16(const cv::Mat& depth);
cv::Mat DepthFromPng16(const cv::Mat& png);

}  // namespace hair
