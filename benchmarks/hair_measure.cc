// Stage B of the reconstruction against a rendered scene's truth (issue 8):
//   hair_measure SCENE RUN [--style ID] [--sigma S --wavelength L --kernel K --smoothing R]  (orientation filters)
//   [--aligned-query OUT.ply]  (the query strands moved into the truth's frame by the camera similarity)
//   [--overlays DIR]  (per frame, the output's lines behind the run's head against the true mask)
// SCENE: a `hairrecon render` folder; RUN: `hairrecon run SCENE/video.mp4 --index IDX -o RUN`.
// --style: the scene's style id in the index (a scene set's style_index; default: read from
// SCENE/../set.json when the scene is in a set).
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "base/json_file.h"
#include "benchmarks/measures/hair_accuracy.h"
#include "formats/strand_formats.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: hair_measure SCENE RUN [--style ID] [--aligned-query OUT.ply] [--overlays DIR]\n");
    return 2;
  }
  // "SET/NAME/" as a shell's completion gives it: without the slash, so that NAME and its set are found.
  std::filesystem::path scene = std::filesystem::path(argv[1]).lexically_normal();
  if (scene.filename().empty()) scene = scene.parent_path();
  const std::filesystem::path run = argv[2];
  std::optional<std::uint64_t> style;
  hair::OrientationOptions orientation;
  std::string aligned_query, overlays;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--style") style = std::stoull(argv[i + 1]);
    else if (a == "--sigma") orientation.sigma = std::stod(argv[i + 1]);
    else if (a == "--wavelength") orientation.wavelength = std::stod(argv[i + 1]);
    else if (a == "--kernel") orientation.kernel_size = std::stoi(argv[i + 1]);
    else if (a == "--smoothing") orientation.response_smoothing = std::stod(argv[i + 1]);
    else if (a == "--aligned-query") aligned_query = argv[i + 1];
    else if (a == "--overlays") overlays = argv[i + 1];
  }
  const std::filesystem::path set = scene.parent_path() / "set.json";
  if (!style && std::filesystem::exists(set)) {
    const nlohmann::json j = hair::ReadJsonFile(set);
    for (const auto& s : j.at("scenes"))
      if (s.at("name").get<std::string>() == scene.filename().string()) style = s.at("style_index").get<std::uint64_t>();
  }
  try {
    const hair::HairAccuracy a = hair::MeasureHair(scene, run, style, orientation, overlays);
    if (!aligned_query.empty()) hair::WriteHairModel(a.query_in_true_frame, aligned_query, hair::StrandFormatFromExtension(aligned_query));
    std::printf("%s\n", scene.filename().c_str());
    std::printf("  hair mask IoU %.3f mean, %.3f min; accuracy %.3f\n", a.mask_iou_mean, a.mask_iou_min, a.mask_accuracy_mean);
    std::string worst;
    for (std::size_t c = 0; c < a.mask_iou.size(); ++c)
      if (a.mask_iou[c] < 0.5) worst += " " + std::to_string(c) + ":" + std::to_string(int(100 * a.mask_iou[c]));
    if (!worst.empty()) std::printf("  frames with hair mask IoU below 0.5 (camera:percent):%s\n", worst.c_str());
    std::printf("  orientation error %.1f deg mean, %.1f median; %.1f mean on the %.0f%% of pixels with confidence >= 0.3\n", a.orientation_mean_deg,
                a.orientation_median_deg, a.orientation_confident_mean_deg, 100 * a.orientation_confident_fraction);
    std::printf("  query strands: %.3f of points within 5 mm / 30 deg of the truth; %.3f of the matched ones point backwards\n", a.query_precision,
                a.query_flipped_fraction);
    std::printf("  lifted 2D strands within 5 mm / 30 deg (undirected): %.3f with the true depth and cameras, %.3f with the run's; %.3f directed after orienting\n",
                a.lift_true_depth_precision, a.lift_estimated_precision, a.lift_estimated_directed_precision);
    std::printf("  true style rank %d%s\n", a.true_style_rank, a.true_style_rank == 0 ? " (not in the top K or unknown)" : "");
    std::printf("  Table 1 hair IoU %.3f +- %.3f\n", a.table1_iou_mean, a.table1_iou_sd);
    std::printf("  Table 1 hair IoU of the true strands: %.3f with the true cameras, %.3f with the run's; behind the true head%s %.3f and %.3f\n",
                a.truth_table1_iou_true_cameras, a.truth_table1_iou_run_cameras, a.wear_hidden ? " and what the person wears" : "",
                a.truth_table1_behind_head_iou, a.truth_table1_behind_head_iou_run_cameras);
    for (const hair::PrecisionRecall& p : a.strands)
      std::printf("  strands at %.0f mm / %.0f deg: precision %.3f recall %.3f F1 %.3f\n", p.distance_mm, p.angle_deg, p.precision, p.recall, p.f1);
    if (a.steps.size() > 1) {
      std::printf("  by step (Table 1 IoU, its precision and recall; the same behind the run's head%s; that against the run's masks; F1 at 2 / 3 / 4 mm; fraction of vertices inside the head):\n", a.wear_hidden ? " and what the person wears" : "");
      for (const hair::HairAccuracy::StepScore& s : a.steps) {
        std::printf("    %-10s %.3f +- %.3f (%.3f, %.3f); %.3f (%.3f, %.3f); %.3f;", s.step.c_str(), s.table1_iou_mean, s.table1_iou_sd, s.table1_precision,
                    s.table1_recall, s.table1_behind_head_iou_mean, s.table1_behind_head_precision, s.table1_behind_head_recall, s.run_masks_behind_head_iou);
        for (const hair::PrecisionRecall& p : s.strands) std::printf(" %.3f", p.f1);
        std::printf("; %.4f\n", s.inside_head_fraction);
      }
      const hair::HairAccuracy::StepScore& out = a.steps.back();
      std::printf("  %s: of the lines behind the head that are not true hair, %.3f over the true head, %.3f over the rest of the person, %.3f over the background\n",
                  out.step.c_str(), out.behind_head_false_on_head, out.behind_head_false_on_person, out.behind_head_false_on_background);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hair_measure: %s\n", e.what());
    return 4;
  }
  return 0;
}
