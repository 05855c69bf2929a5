// dlib's landmarks against the truth by the face's yaw (issue 21): `landmark_measure SCENE ...`
// (folders of `hairrecon render` or `render-set`). Prints, pooled over the scenes, per bin of the
// true camera's azimuth about the face: frames, the fraction with a face found, and the median
// landmark error in face-box widths (inner points on the near side, on the far side, the jaw), and
// the inner points' median horizontal shift, signed by the turn (LandmarkFrameError::inner_shift).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "benchmarks/measures/landmark_accuracy.h"

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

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
  const double edges[] = {0, 10, 20, 30, 45, 60, 90, 180};
  std::printf("| true yaw, degrees | frames | a face found | inner, near side | inner, far side | jaw | inner shift with the turn |\n|---|---|---|---|---|---|---|\n");
  for (std::size_t b = 0; b + 1 < std::size(edges); ++b) {
    int frames = 0, found = 0;
    std::vector<double> near, far, jaw, shift;
    for (const auto& e : all) {
      const double yaw = std::abs(e.yaw_deg);
      if (yaw < edges[b] || yaw >= edges[b + 1]) continue;
      ++frames;
      if (!e.found) continue;
      ++found;
      near.push_back(e.inner_near), far.push_back(e.inner_far), jaw.push_back(e.jaw), shift.push_back(e.inner_shift);
    }
    if (frames == 0) continue;
    std::printf("| %.0f-%.0f | %d | %d (%.0f%%) |", edges[b], edges[b + 1], frames, found, 100.0 * found / frames);
    if (found > 0) {
      std::printf(" %.3f | %.3f | %.3f | %+.3f |\n", Median(near), Median(far), Median(jaw), Median(shift));
    } else {
      std::printf(" | | | |\n");
    }
  }
  return 0;
}
