// The focal length's refit on the sparse points that fit best (recon/a_head_shape/focal_refit.h)
// against a scene's true focal length, on COLMAP models already made:
//   focal_refit_measure [--fraction F] MODEL TRUE_FOCAL_PX [MODEL TRUE_FOCAL_PX ...]
// MODEL: a run's colmap/model_mapped (the mapper's own; colmap/model before the refit existed).
// Per model: the focal length before and after, each one's error against the truth, the points
// trusted; then the mean and largest errors before and after.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "recon/a_head_shape/focal_refit.h"

int main(int argc, char** argv) {
  hair::FocalRefitOptions options;
  int first = 1;
  if (argc > 2 && std::strcmp(argv[1], "--fraction") == 0) options.trusted_fraction = std::atof(argv[2]), first = 3;
  if (argc - first < 2 || (argc - first) % 2 != 0) {
    std::fprintf(stderr, "usage: focal_refit_measure [--fraction F] MODEL TRUE_FOCAL_PX [MODEL TRUE_FOCAL_PX ...]\n");
    return 2;
  }
  double sum_before = 0, sum_after = 0, max_before = 0, max_after = 0;
  int n = 0;
  std::printf("%-60s %9s %9s %8s %8s %8s %8s\n", "model", "before", "after", "err", "err", "trusted", "seconds");
  for (int i = first; i + 1 < argc; i += 2) {
    try {
      hair::ColmapSparseModel model = hair::ReadColmapSparseModel(argv[i]);
      const double truth = std::atof(argv[i + 1]);
      const hair::FocalRefitReport r = hair::RefitFocalOnTrustedPoints(model, options);
      const double before = r.focal_before / truth - 1, after = r.focal_after / truth - 1;
      std::printf("%-60s %9.1f %9.1f %+8.3f %+8.3f %8d %8.2f%s\n", argv[i], r.focal_before, r.focal_after, before, after, r.trusted_points, r.seconds,
                  r.refitted ? "" : ("  not refitted: " + r.why_not).c_str());
      sum_before += std::abs(before), sum_after += std::abs(after);
      max_before = std::max(max_before, std::abs(before)), max_after = std::max(max_after, std::abs(after));
      ++n;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[i], e.what());
      return 3;
    }
  }
  std::printf("mean of %d: |error| %.3f -> %.3f, largest %.3f -> %.3f\n", n, sum_before / n, sum_after / n, max_before, max_after);
  return 0;
}
