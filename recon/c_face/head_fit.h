// Part C of the paper ("Face Model", issue 19), first step: the generic head fitted to the run.
// The paper fits a morphable face model to the frontal frame; no face model with an open licence
// is in Debian, so the project's own generic head (synth/procedural_head.h: 66 landmarks, 7
// shape factors) takes its place. A similarity (about the head centre) and the shape factors are
// fitted to the landmarks stage A triangulated, by Ceres (numeric derivatives through the
// landmarks' placement on the head's implicit surface; a Huber loss on each landmark's distance;
// a prior that keeps each factor near 1, since 49 points on the front of a face say little about
// the back of the head). The head of the fitted shape is then built and placed.
#pragma once

#include <array>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formats/mesh.h"
#include "recon/a_head_shape/head_alignment.h"
#include "synth/procedural_head.h"

namespace hair {

struct HeadFitOptions {
  /// Fit the 7 shape factors as well as the similarity (false: the similarity only).
  bool fit_shape = true;
  /// Fit the rotation too. Off by default: stage A's head frame is the landmarks' similarity
  /// levelled with the camera arc, because landmarks tilt a fit by several degrees (the
  /// detector's biases over a 10 cm face); fitting the rotation to them again undoes that
  /// (measured on the 12 benchmark scenes: the head frame's rotation error 3.9 -> 8.6 degrees).
  bool fit_rotation = false;
  /// The prior's weight, metres of residual per unit of factor: a Gaussian prior of 0.08 on each
  /// factor (heads vary by 5 to 8% in width, height and depth) against landmarks triangulated to
  /// about 8 mm (stage A's landmark RMS on the rendered scenes) gives 0.008 / 0.08 = 0.1: a factor
  /// 0.1 from 1 then costs as much as one landmark 1 cm off.
  double shape_prior = 0.1;
  /// The factors stay in [1 - range, 1 + range].
  double shape_range = 0.3;
  /// Huber loss scale on a landmark's distance, metres: beyond it a landmark counts linearly.
  double robust_scale = 0.006;
  /// The scale stays in [1 / max_scale, max_scale] (the head frame already has the scale of the
  /// generic head's landmarks).
  double max_scale = 1.3;
  /// The fitted head's mesh: level-set voxel, metres, and scalp roots.
  double voxel_size = 0.0025;
  int num_roots = 10'000;

  /// Throws ValueError on a value out of range.
  void Check() const;
  nlohmann::json ToJson() const;
};

struct HeadFit {
  HeadShape shape;                 // The fitted factors.
  Similarity pose;                 // The fitted head's canonical frame to the head frame.
  ProceduralHead head;             // The head of `shape`, canonical frame.
  TriangleMesh mesh;               // `head.mesh` placed by `pose` (head frame).
  std::vector<float> roots, root_normals;  // The scalp roots and normals, placed.
  std::vector<Landmark> landmarks;         // The fitted head's 66, placed.
  std::size_t landmarks_used = 0;
  /// RMS distance of the triangulated landmarks to the generic head's (before) and the fitted
  /// head's (after), metres; and the fit's iterations.
  double rms_generic = 0, rms_fitted = 0;
  int iterations = 0;
  double seconds_fit = 0, seconds_build = 0;
};

/// Fits the generic head to `landmarks` (dlib numbers `ids`, head frame, metres). Throws
/// ValueError with fewer than 6 landmarks that the generic head has.
HeadFit FitHead(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options);

/// The generic head's landmark positions moved by `pose` (for the fit and its tests).
std::vector<std::array<double, 3>> PlacedLandmarks(const std::vector<Landmark>& canonical, const Similarity& pose);

}  // namespace hair
