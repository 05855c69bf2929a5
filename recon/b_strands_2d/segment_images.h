// `hairrecon segment`: hair masks for photos or a video's frames on their own, without a
// reconstruction. Each image is segmented as stage B segments a frame (the project's network by
// default), around the largest face dlib finds when the head is small in the image.
//
// Outputs in the output folder, per image NAME (the photo's file name without its extension,
// or frame-NNNNN for a video):
//   NAME-hair.png     hair probability x 255 (8-bit)
//   NAME-mask.png     the probability at 0.5 (0 / 255)
//   NAME-overlay.jpg  the image with the hair tinted (with `overlay`)
//   segment.json      per image: its source, size, whether a face was found, the hair fraction, seconds
// Every input is read and checked before anything is written; files are written under temporary
// names and renamed, so a bad input leaves the output folder as it was.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/a_head_shape/video_frames.h"
#include "recon/b_strands_2d/hair_segmentation.h"

namespace hair {

struct SegmentImagesOptions {
  HairSegmentationOptions segmentation;
  FaceOptions faces;
  /// A video's frames: the sampling rate, the most frames, their width.
  FrameSamplingOptions frames;
  bool overlay = true;
  /// Faces narrower than this fraction of the image are someone in the background: ignored.
  double min_face_width = 0.05;

  void Check() const;
};

struct SegmentedImage {
  std::string name;        // NAME of the outputs.
  std::string source;      // The photo, or the video and its frame number.
  int width = 0, height = 0;
  bool face = false;       // A face was found and framed the network's crop.
  bool cropped = false;    // The network saw a crop around the head (else the whole image).
  double hair_fraction = 0;  // Of the image's pixels, probability above 0.5.
  double seconds = 0;      // Segmentation alone.
};

struct SegmentImagesResult {
  std::string method;      // "network MODEL" or "graph cut".
  std::vector<SegmentedImage> images;
  double seconds = 0;
};

/// Photos: a photo file, or a folder of them (JPEG, PNG, BMP, TIFF, WebP; not recursive), or a
/// video (mp4, avi, mkv, mov, webm; by extension). Throws IoError when an input cannot be read,
/// FormatError naming the file when it is not a whole image or a decodable video, ValueError for
/// options out of range.
SegmentImagesResult SegmentImages(const std::filesystem::path& input, const std::filesystem::path& output,
                                  const SegmentImagesOptions& options, const ProgressCallback& progress = {});

}  // namespace hair
