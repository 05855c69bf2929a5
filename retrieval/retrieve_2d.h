// 2D retrieval, for the paper's "3D vs. 2D" ablation (section "Experiments"): instead of lifting
// the 2D strands to 3D, every candidate left by pruning is projected into each frame and compared
// there with the frame's 2D strands by Eq. 1 in 2D (nearest projected point whose 2D tangent points
// the same way), summed over the frames. The paper retrieves in 3D because this costs a projection
// of every candidate per frame and because strands seen in many frames (the front) outweigh those
// seen in few (the sides); benchmarks/retrieval_ablation measures both.
//
// The frames are orthographic views around the head at given azimuths (0 is the face's direction,
// +z; positive towards +x), looking at the head centre; a point is seen in a view unless the head
// (a sphere) or the style's own hair in front of it (a depth buffer) hides it.
#pragma once

#include <array>
#include <vector>

#include "formats/oriented_points.h"
#include "index/hair_index.h"
#include "retrieval/retrieve.h"

namespace hair {

struct Retrieval2DOptions {
  /// The frames' azimuths, degrees: by default one every 15 degrees over -75..75 (11 frames).
  std::vector<double> azimuths = {-75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75};
  /// Head centre and the radius of the sphere standing in for the head as an occluder, metres.
  std::array<double, 3> centre{0.0, 1.72, 0.0};
  double head_radius = 0.08;
  /// Depth buffer cell, metres, and how far behind the front a point still counts as seen.
  double pixel = 0.004;
  double depth_tolerance = 0.01;
  /// Points whose projected tangent is shorter than this (strands along the view ray) are not
  /// traced in 2D and are left out.
  double min_projected_tangent = 0.2;
  /// As RetrievalOptions::point_cap, in the image plane (metres at the head: orthographic).
  double point_cap = 0.05;
  int top_k = 20;
  int jobs = 0;

  void Check() const;
};

/// Points of one frame: positions (x, y in the image plane, metres; z = 0) and unit 2D tangents.
using ProjectedView = OrientedPoints;

/// What each frame sees of `points` (a style's samples, or query strands): projected, occluded by
/// the head sphere, and, when `self_occlusion`, by the points themselves (a depth buffer). Query
/// strands, which lie on the visible surface already and are sparse, are not self-occluded.
std::vector<ProjectedView> ProjectIntoViews(const OrientedPoints& points, const Retrieval2DOptions& options, bool self_occlusion);

/// Eq. 1 in 2D summed over the frames (each point capped at `point_cap`); +infinity once the sum
/// passes `give_up_above`. `query` and `style` have one view per frame.
double StrandDistance2D(const std::vector<ProjectedView>& query, const std::vector<ProjectedView>& style, double point_cap,
                        double give_up_above = std::numeric_limits<double>::infinity());

struct Retrieval2DResult {
  std::vector<RankedStyle> ranked;
  std::size_t candidates = 0, query_points = 0;  // Query points: over all frames.
  double seconds_total = 0;
};

/// Ranks `candidates` (from PruneByShape, so that 2D and 3D see the same ones) by StrandDistance2D
/// between the query strands' projections and each candidate's. Deterministic, multi-threaded.
Retrieval2DResult Retrieve2D(const HairIndex& index, const OrientedPoints& query_strands, const std::vector<std::size_t>& candidates,
                             const Retrieval2DOptions& options);

}  // namespace hair
