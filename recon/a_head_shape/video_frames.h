// Stage A, step 1 (the paper, section A): a video becomes a table of sharp frames. Any container
// OpenCV's FFmpeg backend reads (mp4, avi, mkv, mov), rotation metadata applied; frames sampled at
// a fixed rate; blurred frames (motion blur in a hand-held video) dropped by the variance of the
// Laplacian against their neighbours.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"

namespace hair {

struct FrameSamplingOptions {
  /// Frames per second kept from the video (the paper's videos are sampled to a few hundred
  /// frames; 10 fps over a 10 s head turn gives about 100).
  double fps = 10;
  /// At most this many frames, spread evenly over the video (0: no limit).
  int max_frames = 80;
  /// A frame is blurred when its sharpness is below this fraction of the median sharpness of the
  /// frames around it (a window of 9 samples).
  double blur_fraction = 0.6;
  /// Frames wider than this are scaled down to it, pixels (0: keep the size).
  int max_width = 960;

  void Check() const;  // ValueError unless fps > 0, max_frames >= 0, blur_fraction in [0, 1).
};

struct FrameRecord {
  int index = 0;          // Frame number in the video at its native rate.
  double time = 0;        // Seconds.
  double sharpness = 0;   // Variance of the Laplacian of the grey image.
  bool blurred = false;   // Dropped as blurred.
  std::string file;       // Written image, relative to the output folder (kept frames only).
};

struct FrameTable {
  std::string video;      // The source, as given.
  double video_fps = 0;   // Native rate.
  int video_frames = 0;   // Frames decoded.
  int width = 0, height = 0;  // Of the written frames.
  std::vector<FrameRecord> frames;  // Every sampled frame, blurred ones included.

  std::vector<const FrameRecord*> Kept() const;
};

/// Decodes `video`, writes the kept frames as `output_folder/frame-NNNNN.png` (NNNNN: their
/// position among the kept frames). Throws IoError when the file cannot be opened or decoded
/// (naming it and what would fix it), FormatError when it holds no frames.
FrameTable ExtractFrames(const std::filesystem::path& video, const FrameSamplingOptions& options, const std::filesystem::path& output_folder,
                         const ProgressCallback& progress = {});

}  // namespace hair
