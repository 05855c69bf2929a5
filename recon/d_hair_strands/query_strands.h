// 3D query strands (the paper, section D, "2D to initial 3D strands"): 2D strands lifted with the
// frames' depth maps into the head frame; large peaks removed (a vertex farther than
// 0.002 x head width / 0.2 from its neighbour ends the piece); each strand's direction resolved;
// strands merged across frames (same direction, overlapping parts combined) until about 100 remain.
//
// Direction: the paper trains a direction classifier on hand-labelled images. Here the estimate
// is geometric, in the head frame, so it is the same in every view: hair grows out of the scalp
// around the crown and falls under gravity, so from root to tip a strand runs away from the crown
// (outwards on top of the head, downwards at the sides and back). A strand is flipped when more
// than half its points disagree with that estimate (the paper's rule).
#pragma once

#include <array>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "recon/b_strands_2d/strands_2d.h"

namespace hair {

struct QueryStrandOptions {
  /// Peak removal: a vertex farther than peak_distance * head_width / reference_head_width from
  /// the previous one splits the strand there (the paper: 0.002 at a head width of 0.2).
  double peak_distance = 0.002, reference_head_width = 0.2, head_width = 0.15;
  /// Depth along a strand is median-filtered over this many vertices first (depth maps are noisy
  /// per pixel; 1: none).
  int depth_median = 9;
  /// Lifted pieces shorter than this are dropped, metres.
  double min_length = 0.01;
  /// The crown the direction estimate points away from, head frame, metres.
  std::array<double, 3> crown{0.0, 1.84, -0.03};
  /// Merging: two strands overlap where their vertices lie within `merge_distance` with tangents
  /// within 45 degrees; the radius grows by `merge_growth` per round until at most
  /// `target_strands` remain (or `max_merge_distance` is passed; then the longest are kept).
  int target_strands = 100;
  double merge_distance = 0.004, merge_growth = 1.5, max_merge_distance = 0.006;
  /// A strand whose vertices overlap another by this fraction is absorbed by it.
  double absorb_fraction = 0.6;
  /// Vertex spacing of the lifted strands and of the output, metres.
  double spacing = 0.002, output_spacing = 0.005;

  void Check() const;
};

/// One frame's strands lifted: `depth` CV_32F camera z in metres (0: none), camera `frame` of `rig`.
/// Strands are in the head frame, polylines at `spacing`, not yet oriented.
std::vector<std::vector<std::array<double, 3>>> LiftStrands(const std::vector<Strand2d>& strands, const cv::Mat& depth, const CameraRig& rig,
                                                          std::size_t frame, const QueryStrandOptions& options);

/// Flips strands to run root to tip by the crown-and-gravity estimate; returns how many flipped.
std::size_t OrientStrands(std::vector<std::vector<std::array<double, 3>>>& strands, const QueryStrandOptions& options);

/// Merges overlapping strands of the same direction until about `target_strands` remain;
/// resampled at `output_spacing`.
HairModel MergeStrands(std::vector<std::vector<std::array<double, 3>>> strands, const QueryStrandOptions& options);

}  // namespace hair
