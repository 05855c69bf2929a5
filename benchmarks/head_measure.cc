// Part C's head against a rendered scene's truth (issue 19):
//   head_measure SCENE RUN [SCENE RUN ...]
// Per scene: the surface distance of the run's head (head.ply) and of the generic head where the
// head frame puts it to the true head, on the face and the whole head, after the camera
// similarity; the head frame's error without and with the fit's pose. Then the means.
// --refit PARTS: the head fitted again to the run's triangulated landmarks with PARTS free;
// with "skin" in PARTS also to the skin of the run's depth maps, "overall" refitting the overall
// width, height and depth to it, "holdscale" / "holdrotation" keeping the landmarks' scale /
// stage A's rotation, "nonrigid" with the non-rigid displacement. --point-sigma M: the skin points' noise, metres.
#include <cstdio>
#include <cstring>
#include <set>
#include <filesystem>
#include <optional>
#include <string>

#include "benchmarks/measures/head_accuracy.h"

namespace {

// head_measure --texture RUN ...: the texture against the frames it skipped (no truth needed).
int MeasureTextures(int argc, char** argv) {
  double sums[4] = {0, 0, 0, 0};
  int n = 0;
  std::printf("%-28s %8s %9s %-22s %-22s\n", "run", "frames", "samples", "texture: error, PSNR", "flat skin: error, PSNR");
  for (int i = 0; i < argc; ++i) {
    try {
      const hair::TextureAccuracy t = hair::MeasureHeadTexture(argv[i]);
      std::printf("%-28s %8zu %9zu %5.1f, %5.1f dB          %5.1f, %5.1f dB\n", std::filesystem::path(argv[i]).filename().c_str(), t.frames, t.samples, t.mean_abs_error,
                  t.psnr_db, t.flat_mean_abs_error, t.flat_psnr_db);
      if (t.samples == 0) continue;
      const double v[4] = {t.mean_abs_error, t.psnr_db, t.flat_mean_abs_error, t.flat_psnr_db};
      for (int k = 0; k < 4; ++k) sums[k] += v[k];
      ++n;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[i], e.what());
      return 3;
    }
  }
  if (n > 0)
    std::printf("mean of %d: texture %.1f (8-bit sRGB, mean absolute per channel), %.1f dB PSNR; flat skin colour %.1f, %.1f dB\n", n, sums[0] / n, sums[1] / n,
                sums[2] / n, sums[3] / n);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "--texture") return MeasureTextures(argc - 2, argv + 2);
  // --refit rotation,shape | shape | rotation | none: fit again to the run's landmarks with these
  // parts free (and the pose's scale and translation), instead of reading the run's head.
  std::optional<hair::HeadFitOptions> refit;
  bool refit_skin = false;
  double point_sigma = hair::SkinFitOptions().point_sigma;
  if (argc > 2 && std::string(argv[1]) == "--point-sigma") {
    point_sigma = std::stod(argv[2]);
    argv += 2, argc -= 2;
  }
  if (argc > 2 && std::string(argv[1]) == "--refit") {
    // The comma-separated parts of PARTS.
    std::set<std::string> parts;
    for (std::size_t begin = 0; begin <= std::strlen(argv[2]);) {
      const std::string rest = argv[2] + begin;
      const std::size_t comma = rest.find(',');
      parts.insert(rest.substr(0, comma));
      if (comma == std::string::npos) break;
      begin += comma + 1;
    }
    refit.emplace();
    refit->fit_rotation = parts.count("rotation") > 0;
    refit->fit_shape = parts.count("shape") > 0;
    refit_skin = parts.count("skin") > 0;
    refit->skin.non_rigid = parts.count("nonrigid") > 0;
    refit->skin.point_sigma = point_sigma;
    refit->skin.refit_overall_shape = parts.count("overall") > 0;
    refit->skin.refit_scale = parts.count("holdscale") == 0;
    refit->skin.refit_rotation = parts.count("holdrotation") == 0;
    refit->num_roots = 100;
    argv += 2, argc -= 2;
  }
  if (argc < 3 || argc % 2 == 0) {
    std::fprintf(stderr, "usage: head_measure [--point-sigma M] [--refit rotation,shape,skin,overall,holdscale,holdrotation,nonrigid|...|none] SCENE RUN [SCENE RUN ...]\n"
                         "       head_measure --texture RUN [RUN ...]\n");
    return 2;
  }
  double sums[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int n = 0;
  std::printf("%-28s %-26s %-26s %-20s %-20s\n", "scene", "face mm generic -> run", "head mm generic -> run", "frame deg", "frame mm");
  for (int i = 1; i + 1 < argc; i += 2) {
    try {
      const hair::HeadAccuracy a = hair::MeasureHead(argv[i], argv[i + 1], refit ? &*refit : nullptr, refit_skin);
      char face[64], head[64], deg[64], mm[64];
      std::snprintf(face, sizeof face, "%.1f (%.1f) -> %.1f (%.1f)", a.generic_face.mean_mm, a.generic_face.p95_mm, a.run_face.mean_mm, a.run_face.p95_mm);
      std::snprintf(head, sizeof head, "%.1f (%.1f) -> %.1f (%.1f)", a.generic_head.mean_mm, a.generic_head.p95_mm, a.run_head.mean_mm, a.run_head.p95_mm);
      std::snprintf(deg, sizeof deg, "%.2f -> %.2f", a.frame_rotation_deg, a.fitted_rotation_deg);
      std::snprintf(mm, sizeof mm, "%.1f -> %.1f", a.frame_position_mm, a.fitted_position_mm);
      std::printf("%-28s %-26s %-26s %-20s %-20s hair inside the head %.2f%% (%.2f%% by 2 mm)%s\n", std::filesystem::path(argv[i]).filename().c_str(), face, head,
                  deg, mm, 100 * a.hair_inside_fraction, 100 * a.hair_inside_2mm_fraction, a.fitted ? "" : "  (not fitted)");
      if (refit) {
        const hair::HeadShape& f = a.refit_shape;
        std::printf("  refit: scale %.3f, width %.3f height %.3f depth %.3f forehead %.3f jaw %.3f chin %.3f neck %.3f\n", a.refit_scale, f.width, f.height, f.depth,
                    f.forehead, f.jaw, f.chin, f.neck);
      }
      if (a.skin_points > 0) std::printf("  skin points %zu, to the true head %.1f mm signed, %.1f mm mean\n", a.skin_points, a.skin_truth_signed_mm, a.skin_truth_abs_mm);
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
