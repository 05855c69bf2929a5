// Part C's head against a rendered scene's truth (issue 19):
//   head_measure SCENE RUN [SCENE RUN ...]
// Per scene: the surface distance of the run's head (head.ply) and of the generic head where the
// head frame puts it to the true head, on the face and the whole head, after the camera
// similarity; the head frame's error without and with the fit's pose. Then the means.
// --refit PARTS: the head fitted again to the run's triangulated landmarks with PARTS free.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "benchmarks/measures/head_accuracy.h"

int main(int argc, char** argv) {
  // --refit rotation,shape | shape | rotation | none: fit again to the run's landmarks with these
  // parts free (and the pose's scale and translation), instead of reading the run's head.
  std::optional<hair::HeadFitOptions> refit;
  if (argc > 2 && std::string(argv[1]) == "--refit") {
    const std::string what = argv[2];
    refit.emplace();
    refit->fit_rotation = what.find("rotation") != std::string::npos;
    refit->fit_shape = what.find("shape") != std::string::npos;
    refit->num_roots = 100;
    argv += 2, argc -= 2;
  }
  if (argc < 3 || argc % 2 == 0) {
    std::fprintf(stderr, "usage: head_measure [--refit rotation,shape|shape|rotation|none] SCENE RUN [SCENE RUN ...]\n");
    return 2;
  }
  double sums[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int n = 0;
  std::printf("%-28s %-26s %-26s %-20s %-20s\n", "scene", "face mm generic -> run", "head mm generic -> run", "frame deg", "frame mm");
  for (int i = 1; i + 1 < argc; i += 2) {
    try {
      const hair::HeadAccuracy a = hair::MeasureHead(argv[i], argv[i + 1], refit ? &*refit : nullptr);
      char face[64], head[64], deg[64], mm[64];
      std::snprintf(face, sizeof face, "%.1f (%.1f) -> %.1f (%.1f)", a.generic_face.mean_mm, a.generic_face.p95_mm, a.run_face.mean_mm, a.run_face.p95_mm);
      std::snprintf(head, sizeof head, "%.1f (%.1f) -> %.1f (%.1f)", a.generic_head.mean_mm, a.generic_head.p95_mm, a.run_head.mean_mm, a.run_head.p95_mm);
      std::snprintf(deg, sizeof deg, "%.2f -> %.2f", a.frame_rotation_deg, a.fitted_rotation_deg);
      std::snprintf(mm, sizeof mm, "%.1f -> %.1f", a.frame_position_mm, a.fitted_position_mm);
      std::printf("%-28s %-26s %-26s %-20s %-20s hair inside the head %.2f%% (%.2f%% by 2 mm)%s\n", std::filesystem::path(argv[i]).filename().c_str(), face, head,
                  deg, mm, 100 * a.hair_inside_fraction, 100 * a.hair_inside_2mm_fraction, a.fitted ? "" : "  (not fitted)");
      const double v[8] = {a.generic_face.mean_mm, a.run_face.mean_mm, a.generic_head.mean_mm, a.run_head.mean_mm, a.frame_rotation_deg, a.fitted_rotation_deg,
                           a.frame_position_mm, a.fitted_position_mm};
      for (int k = 0; k < 8; ++k) sums[k] += v[k];
      ++n;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[i], e.what());
      return 3;
    }
  }
  std::printf("mean of %d: face %.1f -> %.1f mm, head %.1f -> %.1f mm, frame %.2f -> %.2f deg, %.1f -> %.1f mm (mean distances; p95 in brackets above)\n", n,
              sums[0] / n, sums[1] / n, sums[2] / n, sums[3] / n, sums[4] / n, sums[5] / n, sums[6] / n, sums[7] / n);
  return 0;
}
