// Part C's head against a rendered scene's truth (issue 19): the run's head (head.ply: fitted, or
// the generic head placed) and the generic head where the head frame puts it, each moved into the
// truth's frame by the similarity that best maps the estimated camera centres onto the true ones,
// then their distance to the true head surface (CGAL's closest points), on the face and on the
// whole head above the chin; and the head frame's rotation and position error with and without
// the fit's pose.
#pragma once

#include <filesystem>

#include "recon/c_face/head_fit.h"

namespace hair {

struct SurfaceDistance {
  double mean_mm = 0, p95_mm = 0;
  std::size_t points = 0;
};

struct HeadAccuracy {
  SurfaceDistance generic_face, generic_head;  // The generic head at the head frame's origin.
  SurfaceDistance run_face, run_head;          // RUN/head.ply.
  bool fitted = false;                         // run.json says part C fitted it.
  /// The head frame's error against the truth (the true head sits at the canonical pose): the
  /// estimate's (the generic head's pose), and with the fit's pose composed in.
  double frame_rotation_deg = 0, frame_position_mm = 0;
  double fitted_rotation_deg = 0, fitted_position_mm = 0;
  double alignment_scale = 1;
  /// Of the run's output hair (hair.hair), the vertices inside the run's head (head.ply): the
  /// hair grows from the generic head's scalp, so where the fitted head is larger it pokes in.
  double hair_inside_fraction = 0;
  /// The same, 2 mm or more inside.
  double hair_inside_2mm_fraction = 0;
};

/// `scene`: a `hairrecon render` folder with truth/head.ply and truth/landmarks.json; `run`: its
/// run. `refit`: instead of the run's head.ply, the head fitted again to the run's triangulated
/// landmarks (landmarks.json) with these options (to compare fits without rerunning). Throws
/// IoError or FormatError on missing or bad files.
HeadAccuracy MeasureHead(const std::filesystem::path& scene, const std::filesystem::path& run, const HeadFitOptions* refit = nullptr);

}  // namespace hair
