#include "recon/a_head_shape/video_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "base/errors.h"
#include "formats/image_files.h"

namespace hair {
namespace fs = std::filesystem;

void FrameSamplingOptions::Check() const {
  if (!(fps > 0 && fps <= 240)) throw ValueError("frames: the sampling rate must be in (0, 240] frames per second");
  if (max_frames < 0) throw ValueError("frames: max_frames must not be negative");
  if (!(blur_fraction >= 0 && blur_fraction < 1)) throw ValueError("frames: blur_fraction must be in [0, 1)");
  if (max_width < 0) throw ValueError("frames: max_width must not be negative");
}

std::vector<const FrameRecord*> FrameTable::Kept() const {
  std::vector<const FrameRecord*> kept;
  for (const FrameRecord& f : frames) {
    if (!f.blurred) kept.push_back(&f);
  }
  return kept;
}

namespace {

double Sharpness(const cv::Mat& bgr) {
  cv::Mat grey, laplacian;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Laplacian(grey, laplacian, CV_32F);
  cv::Scalar mean, deviation;
  cv::meanStdDev(laplacian, mean, deviation);
  return deviation[0] * deviation[0];
}

}  // namespace

FrameTable ExtractFrames(const fs::path& video, const FrameSamplingOptions& options, const fs::path& output_folder, const ProgressCallback& progress) {
  options.Check();
  if (!fs::is_regular_file(video)) throw IoError(video.string() + ": no such video file");
  cv::VideoCapture capture;
  if (!capture.open(video.string(), cv::CAP_FFMPEG) || !capture.isOpened()) {
    throw IoError(video.string() + ": OpenCV's FFmpeg backend cannot open it as a video (not a video, or truncated or corrupt; expected an mp4, avi, mkv or mov that ffmpeg decodes)");
  }
  // Rotation metadata (phones) is applied by the FFmpeg backend (its default; asked for anyway).
  capture.set(cv::CAP_PROP_ORIENTATION_AUTO, 1);
  FrameTable table;
  table.video = video.string();
  table.video_fps = capture.get(cv::CAP_PROP_FPS);
  if (!(table.video_fps > 0 && table.video_fps < 1000)) table.video_fps = 30;  // Containers without a rate.
  const double declared = capture.get(cv::CAP_PROP_FRAME_COUNT);

  // Decode everything once, keeping the frames on the sampling grid (the frame count of many
  // containers is only an estimate, so the grid is in time).
  const double step = std::max(1.0, table.video_fps / options.fps);
  std::vector<cv::Mat> images;
  std::vector<int> indices;
  double next = 0;
  cv::Mat frame;
  int n = 0;
  for (;; ++n) {
    if (!capture.read(frame) || frame.empty()) break;
    if (n + 1e-9 >= next) {
      cv::Mat kept = frame;
      if (options.max_width > 0 && frame.cols > options.max_width) {
        const double s = double(options.max_width) / frame.cols;
        cv::resize(frame, kept, cv::Size(options.max_width, int(std::lround(frame.rows * s))), 0, 0, cv::INTER_AREA);
      } else {
        kept = frame.clone();
      }
      images.push_back(kept);
      indices.push_back(n);
      next += step;
    }
    if (progress && n % 30 == 0 && !progress(std::size_t(n), std::size_t(std::max(declared, double(n + 1))))) break;
  }
  table.video_frames = n;
  if (images.empty()) {
    throw FormatError(video.string() + ": no frame could be decoded (the file is empty, truncated at its start or not a video)");
  }
  if (declared > 10 && n < 0.5 * declared) {
    // Truncated files decode a prefix: say so rather than reconstruct from part of the turn.
    throw FormatError(video.string() + ": decoding stopped at frame " + std::to_string(n) + " of " + std::to_string(int(declared)) +
                      " the container declares (truncated or corrupt video; re-encode or re-download it)");
  }
  // Evenly thinned to the frame budget.
  if (options.max_frames > 0 && int(images.size()) > options.max_frames) {
    std::vector<cv::Mat> thinned_images;
    std::vector<int> thinned_indices;
    for (int i = 0; i < options.max_frames; ++i) {
      const auto j = std::size_t(std::lround(double(i) * (images.size() - 1) / (options.max_frames - 1)));
      thinned_images.push_back(images[j]);
      thinned_indices.push_back(indices[j]);
    }
    images.swap(thinned_images);
    indices.swap(thinned_indices);
  }
  table.width = images[0].cols, table.height = images[0].rows;
  std::vector<double> sharpness(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) sharpness[i] = Sharpness(images[i]);

  fs::create_directories(output_folder);
  int written = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    FrameRecord record;
    record.index = indices[i];
    record.time = indices[i] / table.video_fps;
    record.sharpness = sharpness[i];
    const std::size_t lo = i >= 4 ? i - 4 : 0, hi = std::min(images.size(), i + 5);
    std::vector<double> window(sharpness.begin() + std::ptrdiff_t(lo), sharpness.begin() + std::ptrdiff_t(hi));
    std::nth_element(window.begin(), window.begin() + std::ptrdiff_t(window.size() / 2), window.end());
    record.blurred = sharpness[i] < options.blur_fraction * window[window.size() / 2];
    if (!record.blurred) {
      record.file = NumberedPngName("frame", written++);
      WritePngAtomically(images[i], output_folder / record.file);
    }
    table.frames.push_back(record);
  }
  return table;
}

}  // namespace hair
