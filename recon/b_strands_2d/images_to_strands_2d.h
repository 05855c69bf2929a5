// Part B of the paper ("Images to 2D Strands"), the first half of stage B of `hairrecon run`, on
// part A's frames, cameras and depth:
//   hair masks  hair probability per registered frame (hair_segmentation.h); frames whose hair
//               area is below 1/3 of the mean are dropped;
//               a hat or hood over the crown is found in them (CoveredCrown), with a warning;
//   strands 2d  one frame every pi/8 of azimuth: orientation map (orientation_map.h) and strands
//               traced along it in the hair (strands_2d.h).
// Output folder, beside part A's:
//   hair_masks/hair-NNNNN.png       hair probability x 255 per registered frame (camera order)
//   hair_masks/covered-NNNNN.png    with a hat over the crown: its pixels (255) per covered frame
//   strands_2d/orientation-NNNNN.png, strands_2d/strands-NNNNN.png   per strand frame
#pragma once

#include <opencv2/core.hpp>

#include <nlohmann/json_fwd.hpp>

#include <vector>

#include "recon/a_head_shape/head_shape.h"
#include "recon/b_strands_2d/hair_segmentation.h"
#include "recon/b_strands_2d/orientation_map.h"
#include "recon/b_strands_2d/strands_2d.h"

namespace hair {

class StageRunner;

struct Strands2dStageOptions {
  HairSegmentationOptions segmentation;
  OrientationOptions orientation;
  Strand2dOptions strands_2d;
  /// Frames whose hair area is below this fraction of the mean are dropped (the paper: 0.33).
  double min_hair_area = 0.33;
  /// One strand frame every this many degrees of azimuth (the paper: pi/8).
  double strand_frame_step = 22.5;
  /// Something worn over the crown (a hat): hair_segmentation.h's CoveredCrown.
  CrownCoverOptions crown_cover;

  void Check() const;
  /// The options as run.json's "hair" parameters record them.
  nlohmann::json ToJson() const;
};

struct Strands2dResult {
  std::vector<cv::Mat> hair;             // Per camera: CV_32F probability.
  std::vector<int> used;                 // Per camera: 1 unless dropped for a small hair area.
  std::vector<std::size_t> strand_cameras;
  std::vector<std::vector<Strand2d>> traced;  // Per strand camera.
  /// Whether the person wears something over the crown (a hat) in most frames that show it, and
  /// then per camera the covered pixels (CV_8U, 255; empty in frames whose crown is not covered):
  /// hair the frames cannot see, which part D counts as hair for X_h and leaves out of the masks'
  /// judgement. Without it, `covered` is empty.
  bool head_covered = false;
  std::size_t crown_frames = 0, covered_frames = 0;  // Frames that show the crown, and those covered.
  std::vector<cv::Mat> covered;
};

/// Runs part B on `head` (part A's result) with `runner`, in its current run.json section.
/// Throws ValueError when no frame shows hair.
Strands2dResult RunImagesToStrands2d(const HeadShapeResult& head, const Strands2dStageOptions& options, StageRunner& runner);

}  // namespace hair
