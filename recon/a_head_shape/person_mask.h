// Person masks S_i (the paper, section A, uses a semantic segmentation network): automatic, from
// the face and graph cuts. The frame with the surest face is cut by GrabCut (colour models of
// person and background, a graph cut between them) seeded by the face box: the inner face is
// person, the frame's edges away from the head are background. Every other frame is cut from its
// neighbour's mask, outwards in time (eroded: person; dilated: unknown), its own face, when found,
// held as person: the temporal model. The first cut also holds the hair network's sure hair as
// person (strands that show the background through them, and hair below a hat's brim, otherwise
// fall to the background, and every later cut inherits the loss). Optionally a user-supplied
// segmentation network (ONNX or Caffe, through OpenCV's dnn module) replaces the cut.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "base/progress.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/a_head_shape/segmentation_network.h"

namespace hair {

struct PersonMaskOptions {
  /// The cut runs at this width, pixels (masks are scaled back up): GrabCut's cost grows with the
  /// pixel count, and the hull needs no finer silhouettes.
  int work_width = 320;
  /// GrabCut iterations per frame.
  int iterations = 4;
  /// A frame without a face takes its neighbour's mask: the band that stays unknown around it,
  /// as a fraction of the work width (head motion between frames).
  double propagation_band = 0.04;
  /// ONNX or Caffe person segmentation model (empty: the graph cut). Its output channel 0 (or the
  /// class `person_class`) is read as a person probability at the model's input size.
  std::string network;
  int person_class = 15;  // PASCAL VOC's "person", the usual class set of such models.
  int network_input = 513;
  /// The hair network (segmentation_network.h) on the first frame's head, `hair_input` pixels
  /// square, mirrored and averaged: where its probability is above `sure_hair`, shrunk by one of
  /// its pixels (its edge is soft), the first cut's seeds are sure person. On that frame the
  /// person IoU went 0.651 -> 0.928 on a hat scene and 0.82 to 0.87 -> 0.87 to 0.92 on four
  /// benchmark scenes, within 0.015 of the face's seeds alone on the rest (benchmarks/RESULTS.md,
  /// "Hair the person mask misses"). Empty: the face's seeds alone.
  std::string hair_network = DefaultHairNetwork();
  int hair_input = 128;
  int hair_class = 13;  // A network with several output channels: the hair's (as HairSegmentationOptions').
  double sure_hair = 0.9;
  /// When no frame has a face, the middle frame's cut is seeded by a box at its centre, a quarter
  /// of its height wide (a video of a head keeps it in view); off: an error, as before issue 21.
  bool seed_without_face = true;

  void Check() const;
};

/// The hair network's sure hair around `face` in `image` (in the square stage B's network sees:
/// 3 cranium radii each side, its centre a radius below the cranium's), CV_8U at `work_size`;
/// empty without a network or a face's landmarks. Throws IoError when the network cannot be read.
cv::Mat SureHairSeeds(const cv::Mat& image, const FaceDetection& face, const cv::Size& work_size, const PersonMaskOptions& options);

/// One CV_8U mask (255 person) per image, of the image's size. Throws ValueError when no image
/// has a face and `seed_without_face` is off, IoError when the network cannot be read.
std::vector<cv::Mat> ComputePersonMasks(const std::vector<cv::Mat>& images, const std::vector<std::optional<FaceDetection>>& faces,
                                        const PersonMaskOptions& options, const ProgressCallback& progress = {});

/// Intersection over union of two masks (non-zero is inside); 1 when both are empty.
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace hair
