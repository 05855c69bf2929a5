// Queries that imitate what a video gives (issue 5; the paper's query strands come from frames
// within a limited azimuth range): from a style, only strands near its visible outer surface
// within an azimuth range, cut into fragments, about a hundred of them, with 1 to 3 mm of noise
// and a few direction flips; X_h is the part of the rough mesh that faces at least one of the
// cameras (azimuths in the range, `hull_view_elevation` above the horizon): what a visual hull
// carved from those views and labelled by their hair masks would hold (no occlusion test). For
// benchmarks and tests, where the true style is known.
#pragma once

#include <array>
#include <cstdint>

#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "retrieval/retrieve.h"

namespace hair {

struct QueryMakerOptions {
  /// Visible azimuths, degrees: 0 is the face's direction (+z), positive towards +x.
  double azimuth_min = -75, azimuth_max = 75;
  /// The cameras' elevation for X_h, degrees (a face pointing straight up is seen from above).
  double hull_view_elevation = 15;
  /// A strand vertex is on the visible outer surface when it is within this of the rough mesh's
  /// vertices, metres, or within 1.5 mean edge lengths when that is more (coarse meshes).
  double outer_distance = 0.012;
  int fragments = 100;
  /// Fragment arc length, metres.
  double fragment_length_min = 0.03, fragment_length_max = 0.12;
  /// Per-fragment noise standard deviation, drawn uniformly in this range, metres: an offset per
  /// end blended along the fragment (errors are correlated along a strand), plus a fifth of it
  /// independently per vertex.
  double noise_min = 0.001, noise_max = 0.003;
  /// Fraction of fragments whose direction is reversed (a wrong direction estimate).
  double flip_fraction = 0.05;
  /// Arc-length spacing of the query's points, metres (the index's).
  double sample_spacing = 0.005;
  /// Where azimuths are measured from: the head centre, metres.
  std::array<double, 3> centre{0.0, 1.72, 0.0};
  std::uint64_t seed = 1;

  void Check() const;
};

struct MadeQuery {
  HairModel fragments;    // The query strands as polylines (what a reconstruction would write).
  RetrievalQuery query;   // Their samples with tangents, and X_h.
};

/// @param rough_mesh  the style's rough mesh M_i (its outer surface).
MadeQuery MakeVideoLikeQuery(const HairModel& style, const TriangleMesh& rough_mesh, const QueryMakerOptions& options);

}  // namespace hair
