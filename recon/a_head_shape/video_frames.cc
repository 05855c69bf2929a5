#include "recon/a_head_shape/video_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "base/errors.h"
#include "formats/image_files.h"

namespace hair {
namespace fs = std::filesystem;

void FrameSamplingOptions::Check() const {
  if (!(fps > 0 && fps <= 240)) throw ValueError("frames: the sampling rate must be in (0, 240] frames per second");
  if (max_frames < 0) throw ValueError("frames: max_frames must not be negative");
  if (!(blur_fraction >= 0 && blur_fraction < 1)) throw ValueError("frames: blur_fraction must be in [0, 1)");
  if (max_width < 0) throw ValueError("frames: max_width must not be negative");
  if (!(still_fraction >= 0 && still_fraction < 1)) throw ValueError("frames: still_fraction must be in [0, 1)");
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

// A small, slightly blurred grey copy: the motion between two samples is the mean change of it.
cv::Mat MotionThumbnail(const cv::Mat& bgr) {
  constexpr int kWidth = 64;
  cv::Mat grey, small;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const int height = std::max(1, int(std::lround(double(grey.rows) * kWidth / grey.cols)));
  cv::resize(grey, small, cv::Size(kWidth, height), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(3, 3), 0);
  return small;
}

double Motion(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  return cv::mean(difference)[0];
}

// A sample on the time grid: its thumbnail for the motion, and its pixels on disk while the clip
// still fits the budget.
struct Sample {
  int index = 0;
  double time = 0;
  cv::Mat thumbnail;
  double sharpness = 0;
  fs::path file;  // Empty once the clip outgrew the budget.
};

// Which of the samples are kept, at most `count`: evenly over the motion they show (each step's
// motion counted in full from `still_fraction` of the clip's 90th percentile, proportionally
// less below it), or over their order when `by_motion` is off or nothing moves. Over the motion,
// no more are kept than the motion is worth in full steps (plus one), so that a still stretch
// gives no copies of one view; the first sample is always kept.
std::vector<std::size_t> ChooseSamples(const std::vector<Sample>& samples, std::size_t count, bool by_motion, double still_fraction) {
  const std::size_t n = samples.size();
  std::vector<std::size_t> chosen;
  if (count >= n) {
    for (std::size_t i = 0; i < n; ++i) chosen.push_back(i);
    return chosen;
  }
  if (count <= 1) return {0};
  const auto evenly = [&] {
    for (std::size_t k = 0; k < count; ++k) chosen.push_back(std::size_t(std::lround(double(k) * double(n - 1) / double(count - 1))));
    return chosen;
  };
  if (!by_motion || still_fraction <= 0) return evenly();
  std::vector<double> progress(n, 0);  // Cumulative weight along the clip.
  {
    std::vector<double> motion(n - 1);
    for (std::size_t i = 1; i < n; ++i) motion[i - 1] = Motion(samples[i - 1].thumbnail, samples[i].thumbnail);
    std::vector<double> sorted = motion;
    const auto p90 = sorted.begin() + std::ptrdiff_t(0.9 * double(sorted.size() - 1));
    std::nth_element(sorted.begin(), p90, sorted.end());
    const double brisk = *p90;
    if (brisk <= 0) return evenly();
    for (std::size_t i = 1; i < n; ++i) progress[i] = progress[i - 1] + std::min(1.0, motion[i - 1] / (still_fraction * brisk));
    count = std::min(count, std::max<std::size_t>(2, std::size_t(std::ceil(progress.back() - 1e-9)) + 1));
  }
  // Greedy in order: the first sample at or past each target, leaving enough samples for the
  // targets after it, so that the choice is `count` distinct samples in time order.
  const double total = progress.back();
  std::size_t next = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double target = total * double(k) / double(count - 1);
    std::size_t j = next;
    while (j + (count - k) < n && progress[j] + 1e-9 < target) ++j;
    chosen.push_back(j);
    next = j + 1;
  }
  return chosen;
}

cv::VideoCapture OpenVideo(const fs::path& video) {
  cv::VideoCapture capture;
  if (!capture.open(video.string(), cv::CAP_FFMPEG) || !capture.isOpened()) {
    throw IoError(video.string() + ": OpenCV's FFmpeg backend cannot open it as a video (not a video, or truncated or corrupt; expected an mp4, avi, mkv or mov that ffmpeg decodes)");
  }
  // Rotation metadata (phones) is applied by the FFmpeg backend (its default; asked for anyway).
  capture.set(cv::CAP_PROP_ORIENTATION_AUTO, 1);
  return capture;
}

// The frame at `max_width` at most, in `scaled` (or `frame` itself).
const cv::Mat& Scaled(const cv::Mat& frame, int max_width, cv::Mat& scaled) {
  if (max_width <= 0 || frame.cols <= max_width) return frame;
  const double s = double(max_width) / frame.cols;
  cv::resize(frame, scaled, cv::Size(max_width, int(std::lround(frame.rows * s))), 0, 0, cv::INTER_AREA);
  return scaled;
}

}  // namespace

FrameTable ExtractFrames(const fs::path& video, const FrameSamplingOptions& options, const fs::path& output_folder, const ProgressCallback& progress) {
  options.Check();
  if (!fs::is_regular_file(video)) throw IoError(video.string() + ": no such video file");
  cv::VideoCapture capture = OpenVideo(video);
  FrameTable table;
  table.video = video.string();
  table.video_fps = capture.get(cv::CAP_PROP_FPS);
  if (!(table.video_fps > 0 && table.video_fps < 1000)) table.video_fps = 30;  // Containers without a rate.
  const double declared = capture.get(cv::CAP_PROP_FRAME_COUNT);
  const std::size_t expected = declared >= 1 && declared < 1e9 ? std::size_t(declared) : 1;  // For the progress only.
  std::vector<Sample> samples;
  // Whatever stops the extraction early leaves no candidate files behind.
  struct Cleanup {
    std::vector<Sample>* samples;
    ~Cleanup() {
      std::error_code ignored;
      for (const Sample& s : *samples) {
        if (!s.file.empty()) fs::remove(s.file, ignored);
      }
    }
  } cleanup{&samples};
  fs::create_directories(output_folder);
  for (const auto& entry : fs::directory_iterator(output_folder)) {
    if (entry.path().filename().string().rfind("candidate-", 0) == 0) fs::remove(entry.path());  // An interrupted run's.
  }

  // Pass 1: every frame decoded, the samples on the grid kept as thumbnails (2 KB each; past
  // 20,000 samples, 33 minutes at 10 fps, every second one is dropped and the step doubled). While
  // the samples fit the frame budget their pixels are written too (candidate-*.png, renamed or
  // removed at the end), so a clip within the budget is decoded once; a longer one is decoded
  // again for the chosen frames alone. Either way one decoded frame is held at full size.
  constexpr std::size_t kMostThumbnails = 20'000;
  const std::size_t budget = options.max_frames > 0 ? std::size_t(options.max_frames) : std::numeric_limits<std::size_t>::max();
  bool pixels_kept = true;
  double step = 1.0 / options.fps, next_time = 0, last_time = -1, last_interval = 1.0 / table.video_fps;
  int timestamped = 0;
  long written = 0;
  const auto keep_pixels = [&](Sample& sample, const cv::Mat& image) {
    sample.sharpness = Sharpness(image);
    sample.file = output_folder / NumberedPngName("candidate", written++);
    WritePngAtomically(image, sample.file);
  };
  cv::Mat frame, scaled;
  int n = 0;
  for (;; ++n) {
    if (!capture.grab()) break;
    // The frame's own timestamp (variable-rate phone footage); the frame number where the
    // container has none, or where it does not increase. (OpenCV 4.6 reports 0 for the last few
    // frames, those the decoder gives out at the end of the stream: they continue at the last
    // interval seen.)
    double time = capture.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    if (std::isfinite(time) && time > last_time && (n == 0 || time > 0)) {
      ++timestamped;
      if (last_time >= 0) last_interval = time - last_time;
    } else {
      time = last_time < 0 ? double(n) / table.video_fps : last_time + last_interval;
    }
    last_time = time;
    if (time + 1e-6 >= next_time) {
      if (!capture.retrieve(frame) || frame.empty()) break;
      const cv::Mat& kept = Scaled(frame, options.max_width, scaled);
      if (!samples.empty() && (kept.cols != table.width || kept.rows != table.height)) {
        throw FormatError(video.string() + ": frame " + std::to_string(n) + " is " + std::to_string(kept.cols) + " x " + std::to_string(kept.rows) +
                          " pixels after scaling, the first was " + std::to_string(table.width) + " x " + std::to_string(table.height) +
                          " (a stream whose size changes; re-encode it at one size)");
      }
      table.width = kept.cols, table.height = kept.rows;
      Sample sample;
      sample.index = n, sample.time = time, sample.thumbnail = MotionThumbnail(kept);
      if (pixels_kept && samples.size() < budget) {
        keep_pixels(sample, kept);
      } else if (pixels_kept) {
        pixels_kept = false;  // Outgrew the budget: the chosen frames are decoded again.
        for (Sample& s : samples) fs::remove(s.file), s.file.clear();
      }
      samples.push_back(std::move(sample));
      next_time += step;
      if (next_time <= time) next_time = time + step;  // A jump in the timestamps.
      if (samples.size() > kMostThumbnails) {
        std::vector<Sample> halved;
        for (std::size_t i = 0; i < samples.size(); ++i) {
          if (i % 2 == 0) {
            halved.push_back(std::move(samples[i]));
          } else if (!samples[i].file.empty()) {
            fs::remove(samples[i].file);
          }
        }
        samples.swap(halved);
        step *= 2;
        next_time = samples.back().time + step;
      }
    }
    if (progress && n % 30 == 0 && !progress(std::size_t(n), 2 * std::max(expected, std::size_t(n + 1)))) break;
  }
  table.video_frames = n;
  table.duration = std::max(0.0, last_time);
  table.timestamps_from_video = n > 0 && timestamped >= 0.9 * n;
  table.sample_step = step;
  table.samples = int(samples.size());
  if (samples.empty()) {
    throw FormatError(video.string() + ": no frame could be decoded (the file is empty, truncated at its start or not a video)");
  }
  if (declared > 10 && n < 0.5 * declared) {
    // Truncated files decode a prefix: say so rather than reconstruct from part of the turn.
    throw FormatError(video.string() + ": decoding stopped at frame " + std::to_string(n) + " of " + std::to_string(int(declared)) +
                      " the container declares (truncated or corrupt video; re-encode or re-download it)");
  }
  std::vector<std::size_t> chosen = ChooseSamples(samples, std::min(budget, samples.size()), options.spread_by_motion, options.still_fraction);
  std::vector<bool> is_chosen(samples.size(), false);
  for (std::size_t i : chosen) is_chosen[i] = true;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!is_chosen[i] && !samples[i].file.empty()) fs::remove(samples[i].file), samples[i].file.clear();
  }

  // Pass 2, for a clip that outgrew the budget: the chosen frames decoded again (the same
  // decoder gives the same frames in the same order).
  if (!pixels_kept) {
    cv::VideoCapture again = OpenVideo(video);
    std::size_t c = 0;
    for (int m = 0; c < chosen.size(); ++m) {
      if (!again.grab()) {
        throw FormatError(video.string() + ": decoded a second time, the video ended at frame " + std::to_string(m) + " before frame " +
                          std::to_string(samples[chosen[c]].index) + " (a stream that does not decode the same way twice; re-encode it)");
      }
      if (progress && m % 30 == 0 && !progress(expected + std::size_t(m), 2 * std::max(expected, std::size_t(n)))) break;
      if (m != samples[chosen[c]].index) continue;
      if (!again.retrieve(frame) || frame.empty()) throw FormatError(video.string() + ": frame " + std::to_string(m) + " did not decode a second time");
      const cv::Mat& kept = Scaled(frame, options.max_width, scaled);
      if (kept.cols != table.width || kept.rows != table.height) throw FormatError(video.string() + ": frame " + std::to_string(m) + " changed size on a second decoding");
      keep_pixels(samples[chosen[c++]], kept);
    }
    chosen.resize(c);  // Fewer only when the progress callback stopped the decoding.
  }

  int kept_count = 0;
  for (std::size_t c = 0; c < chosen.size(); ++c) {
    Sample& sample = samples[chosen[c]];
    FrameRecord record;
    record.index = sample.index;
    record.time = sample.time;
    record.sharpness = sample.sharpness;
    const std::size_t lo = c >= 4 ? c - 4 : 0, hi = std::min(chosen.size(), c + 5);
    std::vector<double> window;
    for (std::size_t w = lo; w < hi; ++w) window.push_back(samples[chosen[w]].sharpness);
    std::nth_element(window.begin(), window.begin() + std::ptrdiff_t(window.size() / 2), window.end());
    record.blurred = sample.sharpness < options.blur_fraction * window[window.size() / 2];
    if (record.blurred) {
      fs::remove(sample.file);
    } else {
      record.file = NumberedPngName("frame", kept_count++);
      fs::rename(sample.file, output_folder / record.file);
    }
    sample.file.clear();
    table.frames.push_back(record);
  }
  return table;
}

}  // namespace hair
