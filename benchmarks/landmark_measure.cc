// dlib's landmarks against the truth by the face's yaw (issue 21): `landmark_measure SCENE ...`
// (folders of `hairrecon render` or `render-set`), or `landmark_measure --run SCENE RUN ...` for the
// faces the runs placed (faces_tracked.json: dlib's where trusted, the head frame's projection elsewhere). Prints, pooled over the scenes, per bin of the
// true camera's azimuth about the face: frames, the fraction with a face found, and the median
// landmark error in face-box widths (inner points on the near side, on the far side, the jaw), and
// the inner points' median horizontal shift, signed by the turn (LandmarkFrameError::inner_shift).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/measures/landmark_accuracy.h"

namespace {

void PrintBins(const std::vector<hair::LandmarkFrameError>& all, const char* found_label) {
  std::printf("| true yaw, degrees | frames | %s | inner, near side | inner, far side | jaw | inner shift with the turn |\n|---|---|---|---|---|---|---|\n", found_label);
  for (const hair::LandmarkYawBin& b : hair::BinByYaw(all, {0, 10, 20, 30, 45, 60, 90, 180})) {
    std::printf("| %.0f-%.0f | %d | %d (%.0f%%) |", b.yaw_from_deg, b.yaw_to_deg, b.frames, b.found, 100.0 * b.found / b.frames);
    for (double v : {b.inner_near, b.inner_far, b.jaw}) std::isfinite(v) ? std::printf(" %.3f |", v) : std::printf(" |");
    std::isfinite(b.inner_shift) ? std::printf(" %+.3f |\n", b.inner_shift) : std::printf(" |\n");
  }
}

// --run SCENE RUN ...: the faces the runs placed in their registered frames (faces_tracked.json),
// dlib's where trusted and the head frame's projection elsewhere, each in a table of its own.
int MeasureRuns(int argc, char** argv) {
  if (argc < 4 || (argc - 2) % 2 != 0) {
    std::fprintf(stderr, "usage: landmark_measure --run SCENE RUN [SCENE RUN ...]\n");
    return 2;
  }
  std::vector<hair::LandmarkFrameError> detected, projected;
  try {
    for (int i = 2; i + 1 < argc; i += 2) {
      const hair::TrackedLandmarks t = hair::MeasureTrackedLandmarks(argv[i], argv[i + 1]);
      int d = 0, p = 0;
      for (std::size_t k = 0; k < t.errors.size(); ++k) {
        // A frame without a face counts in both tables as a frame where none was placed.
        if (!t.errors[k].found) {
          detected.push_back(t.errors[k]), projected.push_back(t.errors[k]);
        } else if (t.projected[k]) {
          ++p, projected.push_back(t.errors[k]);
          hair::LandmarkFrameError none = t.errors[k];
          none.found = false;
          detected.push_back(none);
        } else {
          ++d, detected.push_back(t.errors[k]);
          hair::LandmarkFrameError none = t.errors[k];
          none.found = false;
          projected.push_back(none);
        }
      }
      std::printf("%s: %zu registered frames, dlib's landmarks in %d, projected in %d\n", argv[i + 1], t.errors.size(), d, p);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "landmark_measure: %s\n", e.what());
    return 1;
  }
  std::printf("\ndlib's landmarks (trusted):\n");
  PrintBins(detected, "dlib's");
  std::printf("\nprojected by the head frame:\n");
  PrintBins(projected, "projected");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "--run") return MeasureRuns(argc, argv);
  if (argc < 2) {
    std::fprintf(stderr, "usage: landmark_measure SCENE [SCENE ...]\n       landmark_measure --run SCENE RUN [SCENE RUN ...]\n");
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
  PrintBins(all, "a face found");
  return 0;
}
