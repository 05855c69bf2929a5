// dlib's landmarks against the truth by the face's yaw (issue 21): `landmark_measure SCENE ...`
// (folders of `hairrecon render` or `render-set`). Prints, pooled over the scenes, per bin of the
// true camera's azimuth about the face: frames, the fraction with a face found, and the median
// landmark error in face-box widths (inner points on the near side, on the far side, the jaw), and
// the inner points' median horizontal shift, signed by the turn (LandmarkFrameError::inner_shift).
#include <cstdio>
#include <vector>

#include "benchmarks/measures/landmark_accuracy.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: landmark_measure SCENE [SCENE ...]\n");
    return 2;
  }
  std::vector<hair::LandmarkFrameError> all;
  try {
    for (int i = 1; i < argc; ++i) {
      const auto errors = hair::MeasureLandmarks(argv[i]);
      int found = 0;
      for (const auto& e : errors) found += e.found;
      std::printf("%s: %zu frames, a face in %d\n", argv[i], errors.size(), found);
      all.insert(all.end(), errors.begin(), errors.end());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "landmark_measure: %s\n", e.what());
    return 1;
  }
  std::printf("| true yaw, degrees | frames | a face found | inner, near side | inner, far side | jaw | inner shift with the turn |\n|---|---|---|---|---|---|---|\n");
  for (const hair::LandmarkYawBin& b : hair::BinByYaw(all, {0, 10, 20, 30, 45, 60, 90, 180})) {
    std::printf("| %.0f-%.0f | %d | %d (%.0f%%) |", b.yaw_from_deg, b.yaw_to_deg, b.frames, b.found, 100.0 * b.found / b.frames);
    if (b.found > 0) {
      std::printf(" %.3f | %.3f | %.3f | %+.3f |\n", b.inner_near, b.inner_far, b.jaw, b.inner_shift);
    } else {
      std::printf(" | | | |\n");
    }
  }
  return 0;
}
