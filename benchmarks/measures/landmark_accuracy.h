// dlib's landmarks on a rendered scene's frames against the true ones (issue 21: from which yaw
// the frontal 68-point model stops being trustworthy). The scene's true 3D landmarks
// (truth/landmarks.json) projected by its true cameras are compared with what DetectFaces finds
// in each frame, in face-box widths, against the true camera's azimuth about the face.
#pragma once

#include <filesystem>
#include <vector>

#include "recon/a_head_shape/face_landmarks.h"

namespace hair {

struct LandmarkFrameError {
  int frame = 0;         // Index in the scene.
  double yaw_deg = 0;    // The true camera's azimuth about the head centre, 0 in front of the face.
  bool found = false;    // DetectFaces gave a face.
  /// Median distance between found and true landmarks over the face-box width: the 51 inner
  /// points (brows, nose, eyes, mouth) on the side of the face turned towards the camera (and the
  /// midline), those on the far side, and the 17 of the jaw line; NaN for a group with none.
  double inner_near = 0, inner_far = 0, jaw = 0;
  /// The inner points' mean horizontal offset (found - true) over the face-box width, times the
  /// sign of the yaw: a bias that the sign of the face's turn sets shows as the same sign in every
  /// frame (a bias of the head frame's yaw follows from it).
  double inner_shift = 0;
};

/// Frames pooled in a bin of |yaw|: the medians of their errors over the frames with a face (NaN
/// where no frame has a landmark of that group).
struct LandmarkYawBin {
  double yaw_from_deg = 0, yaw_to_deg = 0;
  int frames = 0, found = 0;
  double inner_near = 0, inner_far = 0, jaw = 0, inner_shift = 0;
};

/// Bins of |yaw| between consecutive `edges_deg` (ascending); bins without frames left out.
std::vector<LandmarkYawBin> BinByYaw(const std::vector<LandmarkFrameError>& errors, const std::vector<double>& edges_deg);

/// Every frame of `scene` (a `hairrecon render` folder with truth/landmarks.json). Throws
/// IoError or FormatError naming the file when the scene is incomplete.
std::vector<LandmarkFrameError> MeasureLandmarks(const std::filesystem::path& scene, const FaceOptions& options = FaceOptions());

/// The faces a run placed (faces_tracked.json of `hairrecon run` on `scene`, at the scene's frame
/// size) against the truth, per registered frame: `found` when the run placed a face there. The
/// errors are over the landmarks the run marks visible, in face-box widths: dlib's box width at the
/// head's distance, calibrated on the frames where the run's landmarks are dlib's. `projected`
/// per entry of the result: whether that frame's landmarks are the head frame's projection.
struct TrackedLandmarks {
  std::vector<LandmarkFrameError> errors;
  std::vector<bool> projected;
};
TrackedLandmarks MeasureTrackedLandmarks(const std::filesystem::path& scene, const std::filesystem::path& run);

}  // namespace hair
