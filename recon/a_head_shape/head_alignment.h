// The canonical head frame (the paper, section A): facial landmarks seen in several registered
// frames are triangulated to 3D, and a similarity transform takes them onto the generic head's
// landmarks, so that the cameras, the hull and everything after live in the frame of the
// database (metres, y up, face towards +z, head centre at (0, 1.72, 0)). Then each camera's
// azimuth gamma_i about the head centre, and the high-confidence azimuth ranges
// [min gamma - pi/2, max gamma - pi/2] and [min gamma + pi/2, max gamma + pi/2].
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "synth/procedural_head.h"

namespace hair {

struct HeadAlignmentOptions {
  /// A landmark is triangulated from at least this many frames...
  int min_views = 3;
  /// ...whose rays span at least this angle, degrees.
  double min_ray_angle = 3;
  /// Observations farther than this from the reprojected point are dropped, pixels.
  double max_reprojection_error = 6;
  /// At least this many landmarks are needed for the transform.
  int min_landmarks = 8;
  /// Levels the head frame with the cameras' arc: a head turning left and right (or a camera
  /// carried around it) moves the camera centres in a plane normal to the head's vertical axis.
  /// When the centres span at least `level_min_span` degrees of azimuth and lie close to a plane,
  /// the landmark fit's rotation is corrected so that the plane's normal is vertical (the fit's
  /// yaw is kept; scale and translation are refitted to the landmarks). Landmark detectors place
  /// points on a face with biases of several millimetres, which tilts a fit over a 10 cm face by
  /// several degrees; the arc spans tens of centimetres.
  bool level_with_camera_arc = true;
  double level_min_span = 40;
  /// Largest tilt the levelling may correct, degrees (beyond it the arc is not horizontal).
  double level_max_tilt = 20;

  void Check() const;
};

/// A similarity x' = scale * rotation * x + translation.
struct Similarity {
  double scale = 1;
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // Row-major.
  std::array<double, 3> translation{};

  std::array<double, 3> Apply(const std::array<double, 3>& p) const;
  /// Cameras moved with the points: the same pixels, depths times `scale`.
  CameraRig Apply(const CameraRig& rig) const;
  /// Vertices moved (normals turned) in place.
  void ApplyTo(TriangleMesh& mesh) const;
  /// Strand points moved in place.
  void ApplyTo(HairModel& hair) const;
  /// The similarity that undoes this one.
  Similarity Inverse() const;
  /// The rotation's angle, degrees.
  double RotationDegrees() const;
};

/// outer o inner: the similarity that applies `inner`, then `outer`.
Similarity Compose(const Similarity& outer, const Similarity& inner);

/// Least-squares similarity from `from` onto `to` (Umeyama 1991); throws ValueError when fewer than
/// three points or a degenerate set.
Similarity FitSimilarity(const std::vector<std::array<double, 3>>& from, const std::vector<std::array<double, 3>>& to);

struct HeadAlignment {
  Similarity model_to_head;             // Structure-from-motion frame to head frame.
  CameraRig cameras;                    // In the head frame.
  std::vector<int> landmark_ids;        // dlib numbers of the landmarks used.
  std::vector<std::array<double, 3>> landmarks;  // Their triangulated positions, head frame.
  double landmark_rms = 0;              // Residual to the generic head's landmarks, metres.
  double levelling_degrees = 0;         // Rotation applied by the levelling (0: none).
  std::vector<double> azimuths;         // Per camera of `cameras`, radians: atan2(x, z) of the centre about the head centre.
  double azimuth_min = 0, azimuth_max = 0;
  /// [R1, R2] and [R3, R4] of the paper, radians.
  std::array<double, 4> confident_ranges{};
};

/// `faces` per camera of `rig` (same order). Throws ValueError naming the shortfall when too few
/// landmarks triangulate ("the face was found in N frames ...").
HeadAlignment AlignToHead(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, const std::vector<Landmark>& generic_landmarks,
                          const HeadAlignmentOptions& options);

/// The paper's view confidence of a point at azimuth `gamma` (radians): 1 inside the confident
/// ranges, falling as a Gaussian of sigma pi/18 with the angle to the nearest range outside them.
double ViewConfidence(const std::array<double, 4>& confident_ranges, double gamma);

/// Azimuth about the head centre, radians: 0 in front (+z), positive towards +x.
double HeadAzimuth(const std::array<double, 3>& p);

}  // namespace hair
