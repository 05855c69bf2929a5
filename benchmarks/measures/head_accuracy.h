// Part C's head against a rendered scene's truth (issue 19): the run's head (head.ply: fitted, or
// the generic head placed) and the generic head where the head frame puts it, each moved into the
// truth's frame by the similarity that best maps the estimated camera centres onto the true ones,
// then their distance to the true head surface (CGAL's closest points), on the face and on the
// whole head above the chin; the head frame's rotation and position error, and those of the frame
// the fitted head implies (the similarity from the generic head's landmarks to the fitted head's);
// and the texture against the frames it was not made from.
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
  /// estimate's (the generic head's pose), and the fitted head's (the similarity from the generic
  /// head's landmarks to the fitted head's, composed in).
  double frame_rotation_deg = 0, frame_position_mm = 0;
  double fitted_rotation_deg = 0, fitted_position_mm = 0;
  double alignment_scale = 1;
  /// Of the run's output hair (hair.hair), the vertices inside the run's head (head.ply): the
  /// hair grows from the generic head's scalp, so where the fitted head is larger it pokes in.
  double hair_inside_fraction = 0;
  /// The same, 2 mm or more inside.
  double hair_inside_2mm_fraction = 0;
  /// With a refit to the skin: its points' mean signed and mean absolute distance to the true
  /// head (positive outside), mm: the depth maps' bias and noise on the skin.
  std::size_t skin_points = 0;
  HeadShape refit_shape;
  double refit_scale = 1;
  double skin_truth_signed_mm = 0, skin_truth_abs_mm = 0;
};

/// `scene`: a `hairrecon render` folder with truth/head.ply and truth/landmarks.json; `run`: its
/// run. `refit`: instead of the run's head.ply, the head fitted again to the run's triangulated
/// landmarks (landmarks.json) with these options (to compare fits without rerunning), and to the
/// skin of the run's depth/, hair_masks/ and masks/ when `refit_skin`. Throws IoError or
/// FormatError on missing or bad files.
HeadAccuracy MeasureHead(const std::filesystem::path& scene, const std::filesystem::path& run, const HeadFitOptions* refit = nullptr, bool refit_skin = false);

/// The run's head texture against the frames it was not made from: every camera the texture
/// skipped (HeadTextureOptions::frame_step), each head vertex that camera sees (in front of the
/// head's own depth, facing it by a cosine of 0.5 or more, on the person, not hair) compared with
/// the frame's pixel. Needs no truth, so it applies to real videos. 8-bit sRGB.
struct TextureAccuracy {
  std::size_t frames = 0, samples = 0;
  double mean_abs_error = 0, psnr_db = 0;            // The texture (head.ply's vertex colours).
  double flat_mean_abs_error = 0, flat_psnr_db = 0;  // Every vertex the mean skin colour instead.
};

/// Throws IoError or FormatError on missing or bad files; a run without a textured head.ply is a
/// FormatError.
TextureAccuracy MeasureHeadTexture(const std::filesystem::path& run);

}  // namespace hair
