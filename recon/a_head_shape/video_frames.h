// Stage A, step 1 (the paper, section A): a video becomes a table of sharp frames. Any container
// OpenCV's FFmpeg backend reads (mp4, avi, mkv, mov), rotation metadata applied; frames sampled on
// a grid in time (the frames' own timestamps, so that 60 fps and variable-rate phone footage give
// the same grid as 30 fps); a clip with more samples than the frame budget thinned to it by the
// motion it shows, so that stretches where nothing moves cost no frames; blurred frames (motion
// blur in a hand-held video) dropped by the variance of the Laplacian against their neighbours.
// Memory stays bounded whatever the clip's length or size: one decoded frame is held at full
// size, the samples as 64-pixel thumbnails, the chosen frames on disk.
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
  /// When the clip holds more samples than max_frames, the frames are spread evenly over the
  /// motion the clip shows rather than over its time, and no more are kept than the motion is
  /// worth in full steps (false: over the time, max_frames of them).
  bool spread_by_motion = true;
  /// A sample's motion (the mean grey change from the sample before, on a 64-pixel-wide
  /// thumbnail) counts in full from this fraction of the clip's brisk motion (its 90th
  /// percentile) and proportionally less below it: a still stretch counts for almost nothing.
  double still_fraction = 0.5;

  void Check() const;  // ValueError unless fps in (0, 240], max_frames >= 0, blur_fraction and still_fraction in [0, 1), max_width >= 0.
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
  double duration = 0;    // Seconds, the last decoded frame's timestamp.
  bool timestamps_from_video = false;  // Nine in ten frames or more had their own timestamps (else frame number / native rate).
  double sample_step = 0;  // Seconds between the samples the frames were chosen from (1 / fps; doubled each time a clip of over half an hour passes 20,000 samples).
  int samples = 0;         // Samples on that grid, before the thinning to max_frames.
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
