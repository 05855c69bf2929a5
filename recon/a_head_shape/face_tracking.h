// The face in every registered frame (issue 21): dlib's detector finds a face only up to about 30
// to 45 degrees of yaw, and its 68-point model is frontal. Once the head frame is known, the
// registered cameras say where the face is in every frame, whether the detector found it or not:
// the generic head's landmarks projected, each marked visible where the head's surface there
// faces the camera and nothing of the head lies in between. Detected landmarks are kept where
// they are trustworthy (up to `trusted_yaw`); elsewhere the projected ones stand in. Each frame
// says where its landmarks come from and how far off they are expected to be.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "formats/cameras.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "synth/procedural_head.h"

namespace hair {

struct FaceTrackingOptions {
  /// Detected landmarks are kept up to this yaw, degrees: dlib's inner points lie 0.026 to 0.042
  /// face-box widths (median) from the truth up to 45 degrees and 0.13 beyond (benchmarks/
  /// RESULTS.md, "From which yaw dlib's landmarks can be trusted").
  double trusted_yaw = 45;
  /// A landmark is visible where the head's outward normal faces the camera by at least this
  /// cosine, and no part of the head lies between it and the camera.
  double min_facing = 0.1;
  /// Beyond this yaw no face is placed (the back of the head), degrees.
  double max_yaw = 110;

  void Check() const;
};

enum class FaceSource { kDetected, kProjected };

struct TrackedFace {
  FaceSource source = FaceSource::kProjected;
  double yaw_degrees = 0;   // The camera's azimuth about the head (0: facing it; positive: the face's left side).
  cv::Rect box;             // dlib's box where it was detected; else the projected landmarks' bounds.
  std::array<cv::Point2f, 68> landmarks{};  // Pixels, dlib numbering (60 and 64, which the generic head lacks, are projected as the mouth's corners 48 and 54).
  std::array<bool, 68> visible{};           // Per landmark: on the side of the head the camera sees.
  int visible_count = 0;
  /// The landmarks' expected error, face-box widths (median over the inner points): for detected
  /// ones the detector's error measured on the renderer's scenes at this yaw; for projected ones
  /// how far the projection lies from the detector's trusted landmarks in this run's frames that
  /// have both (the head frame's own error, plus the detector's); negative when no frame has both.
  double expected_error = -1;
};

/// `cameras` in the head frame (one per registered frame), `detected` per camera (the same
/// order), `shape` the head whose landmarks are projected (the generic head's, which the head
/// frame is fitted to). Per camera: the face, or none beyond `max_yaw` or behind the camera.
std::vector<std::optional<TrackedFace>> TrackFaces(const CameraRig& cameras, const std::vector<std::optional<FaceDetection>>& detected,
                                                   const HeadShape& shape, const FaceTrackingOptions& options);

/// faces_tracked.json's entry for one frame (null for none).
nlohmann::json TrackedFaceJson(const std::optional<TrackedFace>& face);

}  // namespace hair
