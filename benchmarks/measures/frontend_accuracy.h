// Stage A's results against a rendered scene's truth (issue 7's measures): the benchmarks print
// them (benchmarks/frontend_measure) and the end-to-end tests bound them.
#pragma once

#include <filesystem>

namespace hair {

struct CameraAccuracy {
  double position_mean_mm = 0, position_p95_mm = 0;
  double rotation_mean_deg = 0, rotation_p95_deg = 0;
};

struct DepthAccuracy {
  double median_mm = 0, mean_mm = 0;  // |estimated - true| camera z.
  std::size_t pixels = 0;
};

struct FrontEndAccuracy {
  int sampled = 0, kept = 0, registered = 0, frames_with_face = 0;
  double azimuth_min_deg = 0, azimuth_max_deg = 0;            // Estimated, head frame.
  double true_azimuth_min_deg = 0, true_azimuth_max_deg = 0;  // Of the registered frames.
  CameraAccuracy head_frame;  // As estimated: the head frame from the landmarks.
  CameraAccuracy aligned;     // After the similarity that best maps the estimated centres to the true ones.
  double alignment_scale = 1;  // That similarity's scale (1: the head frame's scale is right).
  /// The head frame's error, from that similarity: its rotation's angle and the part of it about
  /// the vertical (yaw, signed: positive turns the estimated face towards +x), degrees, and how
  /// far from the true head centre the estimated one lies, mm; the tilt is the angle between the
  /// estimated and the true up.
  double frame_rotation_deg = 0, frame_yaw_deg = 0, frame_tilt_deg = 0, frame_centre_mm = 0;
  double mask_iou_mean = 0, mask_iou_min = 0, mask_iou_p10 = 0;
  /// Hull IoU above the chin (y > 1.58; below it the masks hold a neck the true volume does not):
  /// the estimate against the hull carved from the true masks and cameras (the error of the
  /// estimation alone), the estimate against the true head-and-hair volume, and the true-mask
  /// hull against that volume (the visual hull's own limit).
  double hull_iou_true_mask_hull = 0, hull_iou_true_volume = 0, true_mask_hull_iou_true_volume = 0;
  /// Of each run's person mask, within the rows the run's hull projects to, the share the hull's
  /// silhouette covers (mean over the cameras; 1: every silhouette explained by the cameras).
  double hull_silhouette_coverage = 0;
  /// The run's head frame's check (CraniumOnPersonMasks): the share of the generic cranium, placed
  /// by the run's cameras, on the run's person masks (-1: no camera sees it).
  double cranium_on_person = -1;
  /// Depth on hair and skin pixels, as estimated and with the depths times alignment_scale.
  DepthAccuracy hair_depth, skin_depth, hair_depth_scaled, skin_depth_scaled;
};

/// `scene`: a folder of `hairrecon render` (default procedural head); `run`: the output of
/// `hairrecon run scene/video.mp4`. Throws IoError or FormatError on missing or bad files.
FrontEndAccuracy MeasureFrontEnd(const std::filesystem::path& scene, const std::filesystem::path& run);

}  // namespace hair
