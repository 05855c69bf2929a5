// Measures stage A of the reconstruction (issue 7) against rendered scenes' truth:
//   frontend_measure SCENE RUN [SCENE RUN ...]
// (RUN: the output folder of `hairrecon run SCENE/video.mp4`). Prints the registered-frame
// ratio; camera position and rotation errors, as estimated (head frame from the landmarks) and
// after a similarity alignment to the true centres; person-mask IoU; visual-hull IoU against the
// hull carved from the true masks and cameras and against the true head-and-hair volume; depth
// errors on hair and skin pixels; stage times (from run.json).
#include <nlohmann/json.hpp>

#include <cstdio>

#include "base/json_file.h"
#include "benchmarks/measures/frontend_accuracy.h"

using json = nlohmann::json;

int main(int argc, char** argv) {
  if (argc < 3 || argc % 2 == 0) {
    std::fprintf(stderr, "usage: frontend_measure SCENE RUN [SCENE RUN ...]\n");
    return 2;
  }
  try {
    for (int i = 1; i + 1 < argc; i += 2) {
      const hair::FrontEndAccuracy a = hair::MeasureFrontEnd(argv[i], argv[i + 1]);
      std::printf("%s\n", argv[i]);
      std::printf("  frames %d kept of %d; registered %d (ratio %.3f); a face found in %d\n", a.kept, a.sampled, a.registered, double(a.registered) / a.kept, a.frames_with_face);
      std::printf("  azimuths estimated %.1f to %.1f deg, true %.1f to %.1f deg\n", a.azimuth_min_deg, a.azimuth_max_deg, a.true_azimuth_min_deg, a.true_azimuth_max_deg);
      std::printf("  cameras in the head frame: position mean %.1f mm, p95 %.1f mm; rotation mean %.2f deg, p95 %.2f deg\n", a.head_frame.position_mean_mm,
                  a.head_frame.position_p95_mm, a.head_frame.rotation_mean_deg, a.head_frame.rotation_p95_deg);
      std::printf("  after a similarity:        position mean %.1f mm, p95 %.1f mm; rotation mean %.2f deg, p95 %.2f deg (its scale %.4f)\n",
                  a.aligned.position_mean_mm, a.aligned.position_p95_mm, a.aligned.rotation_mean_deg, a.aligned.rotation_p95_deg, a.alignment_scale);
      std::printf("  head frame error: rotation %.2f deg (yaw %+.2f deg, tilt %.2f deg), head centre %.1f mm, scale %.4f\n", a.frame_rotation_deg,
                  a.frame_yaw_deg, a.frame_tilt_deg, a.frame_centre_mm, a.alignment_scale);
      std::printf("  the generic cranium on the person masks (the head frame's check): %.3f\n", a.cranium_on_person);
      std::printf("  person-mask IoU mean %.4f, p10 %.4f, min %.4f\n", a.mask_iou_mean, a.mask_iou_p10, a.mask_iou_min);
      std::printf("  hull IoU above the chin: against the true-mask hull %.4f, against the true volume %.4f (the true-mask hull against it: %.4f)\n",
                  a.hull_iou_true_mask_hull, a.hull_iou_true_volume, a.true_mask_hull_iou_true_volume);
      std::printf("  the hull's silhouettes cover %.4f of the person masks (within their rows)\n", a.hull_silhouette_coverage);
      if (a.hair_depth.pixels > 0) {
        std::printf("  depth error, median / mean mm: hair %.1f / %.1f, skin %.1f / %.1f; with the scale corrected: hair %.1f / %.1f, skin %.1f / %.1f\n",
                    a.hair_depth.median_mm, a.hair_depth.mean_mm, a.skin_depth.median_mm, a.skin_depth.mean_mm, a.hair_depth_scaled.median_mm,
                    a.hair_depth_scaled.mean_mm, a.skin_depth_scaled.median_mm, a.skin_depth_scaled.mean_mm);
      }
      const json run = hair::ReadJsonFile(std::string(argv[i + 1]) + "/run.json");
      std::printf("  stages:");
      for (const json& s : run["stages"]) std::printf(" %s %.1f s%s;", s["name"].get<std::string>().c_str(), s["seconds"].get<double>(), s["reused"].get<bool>() ? " (reused)" : "");
      std::printf(" total %.1f s\n", run.value("seconds", 0.0));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frontend_measure: %s\n", e.what());
    return 1;
  }
  return 0;
}
