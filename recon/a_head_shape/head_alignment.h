// The canonical head frame (the paper, section A): facial landmarks seen in several registered
// frames are triangulated to 3D, and a similarity transform takes them onto the generic head's
// landmarks, so that the cameras, the hull and everything after live in the frame of the
// database (metres, y up, face towards +z, head centre at (0, 1.72, 0)). Then each camera's
// azimuth gamma_i about the head centre, and the high-confidence azimuth ranges
// [min gamma - pi/2, max gamma - pi/2] and [min gamma + pi/2, max gamma + pi/2].
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "synth/procedural_head.h"

namespace hair {

/// How a head frame was found, surest first.
enum class HeadFrameSource {
  kTriangulated,  // Landmarks triangulated from several frames, fitted to the generic head's.
  kReprojected,   // The generic head's landmarks fitted to a few frames' detections (PnP, Ceres).
  kSilhouette,    // No landmarks: the cameras' aim, the silhouette's width, skin for the face's direction.
};
const char* HeadFrameSourceName(HeadFrameSource source);
/// The source a user names (`hairrecon run --head-frame`): "landmarks", "few" or "silhouette";
/// throws ValueError on another name.
HeadFrameSource ParseHeadFrameSource(const std::string& name);

struct HeadAlignmentOptions {
  /// A landmark is triangulated from at least this many frames...
  int min_views = 3;
  /// ...whose rays span at least this angle, degrees.
  double min_ray_angle = 3;
  /// Observations farther than this from the reprojected point are dropped, pixels.
  double max_reprojection_error = 6;
  /// At least this many landmarks are needed for the transform.
  int min_landmarks = 8;
  /// With the face found in fewer registered frames than this, the head frame is the generic head
  /// fitted to their detections by reprojection (as when too few landmarks triangulate) where that
  /// fit succeeds: on 6 scenes with 3 to 6 such frames it was the surer of the two in 5, 27.96
  /// degrees off against 4.07 at worst; from about 6 frames on they are even, and with 28 to 66
  /// (the benchmark) the triangulation is better (benchmarks/RESULTS.md, "Few frames with a face").
  int min_triangulation_frames = 6;
  /// Beyond this yaw of a frame (degrees, from a first fit), its landmarks on the far side of the
  /// face are left out: hidden behind the nose, they are guessed by dlib's frontal shape model
  /// (0: every landmark counts).
  double far_side_yaw = 20;
  /// Beyond this yaw (degrees, from a first fit) a frame's landmarks are left out altogether:
  /// dlib's inner points lie 0.026 to 0.042 face-box widths (median) from the truth up to 45
  /// degrees and 0.13 to 0.35 beyond (benchmarks/RESULTS.md, "From which yaw dlib's landmarks can
  /// be trusted"). 90: every frame counts.
  double max_landmark_yaw = 45;
  /// Faces in views this many degrees of camera azimuth round from every other view with a face,
  /// in a smaller group, are left out before any fit (DropIsolatedFaces; 0: none): dlib's frontal
  /// model placed on a near profile, 35 degrees beyond the other detections on the wear set's
  /// bob, lay 0.55 face-box widths off and put the few-frames fit 64 mm from the cameras' aim.
  double isolated_face_gap = 20;
  /// The triangulation's head frame refitted by reprojection: the generic head's landmarks
  /// against the detections the triangulation kept, in pixels (off: the similarity between the
  /// triangulated and the generic landmarks, in metres). Rays a few degrees apart fix depth
  /// poorly; the stage A head frame's mean error on the 12 benchmark scenes 2.39 -> 1.50 degrees,
  /// the wear set's bob 16.5 -> 5.6 (benchmarks/RESULTS.md, "The triangulation refitted"). Kept
  /// only where the cameras' arc levels it (level_with_camera_arc), which sets its tilt.
  bool refine_by_reprojection = true;
  /// A warning when the triangulated landmarks fit the generic head worse than this, metres RMS:
  /// 7 to 14 mm on the 12 benchmark scenes; 16.7 mm where dlib's landmarks, misled by a bob and
  /// glasses, put the head frame 35 degrees off (the `wear` scenes; benchmarks/RESULTS.md, "Hats
  /// and glasses").
  double warn_landmark_rms = 0.015;
  /// Beyond warn_landmark_rms the triangulation is not used (when the source is chosen here and
  /// `few_faces` is on): the head frame is the few-frames fit where the cameras' aim agrees with
  /// it, or else the silhouette's frame turned to the landmarks' direction of the face; the loose
  /// triangulation stays, with its warning, only where both fail.
  bool replace_loose_fit = true;
  /// A head frame from landmarks (triangulated, or the few-frames fit) is trusted only where the
  /// generic head's cranium it places falls on the person masks (CraniumOnPersonMasks) at least
  /// this much on average: hair and shoulders only add to a person's outline, so a right frame
  /// puts 0.96 to 1 of it there on the rendered scenes, and one whose scale or turn is far off
  /// does not (0.74 on the wear set's bob with glasses, where dlib's landmarks fit within 12 mm
  /// RMS but put the frame 39 degrees and a scale of 1.75 off; benchmarks/RESULTS.md, "The head
  /// inside the person"). A triangulation below it is replaced as a loose fit is; 0: not checked.
  double min_cranium_on_person = 0.9;
  /// Levels the head frame with the cameras' arc: a head turning left and right (or a camera
  /// carried around it) moves the camera centres in a plane normal to the head's vertical axis,
  /// and keeps each camera's x axis level. When the centres span at least `level_min_span`
  /// degrees of azimuth, the landmark fit's rotation is corrected so that that normal is vertical
  /// (the fit's yaw is kept; scale and translation are refitted to the landmarks). Landmark detectors place
  /// points on a face with biases of several millimetres, which tilts a fit over a 10 cm face by
  /// several degrees; the arc spans tens of centimetres.
  bool level_with_camera_arc = true;
  double level_min_span = 40;
  /// Largest tilt the levelling may correct, degrees (beyond it the arc is not horizontal).
  double level_max_tilt = 20;
  /// Level with the cameras' x axes, not the plane of their centres: a camera held upright keeps
  /// its x axis level however it pitches, and a head that nods before a fixed camera turns about
  /// that axis, while a selfie's centres at a varying distance and a constant elevation lie on a
  /// cone, not a plane. On the 12 benchmark scenes the head frame's tilt fell from 0.6-6.3 degrees
  /// to 0.0-1.4 (benchmarks/RESULTS.md, "Faces seen little").
  bool level_by_camera_axes = true;
  /// When too few landmarks triangulate (the face seen in few frames, or none), the head frame
  /// is found another way instead of stopping (issue 21): from the frames with landmarks by
  /// perspective-n-point against the generic head, or, with no landmarks at all, from where the
  /// cameras aim, the person's silhouette and where skin is seen. Off: the error as before.
  bool few_faces = true;
  /// A frame's landmarks count in the few-faces fit when the generic head reprojects onto them
  /// within this many face-box widths (RMS); a frontal model thrown by a turned face does not.
  double max_pnp_error = 0.06;
  /// ...and when the head they place lies within this of where the cameras' optical axes meet,
  /// metres (a video of a head keeps it in view).
  double max_aim_offset = 0.06;
  /// Without landmarks, the scale comes from how far the silhouette's top lies above the head
  /// centre, taken to be this far, metres: the median top of the default database's hair (0.179 m
  /// above the centre, 0.172 to 0.202 from the 10th to the 90th percentile), seen from 0.6 m
  /// (3.5% further out). Hair lies thinner on the crown than at the sides (the silhouette's width
  /// at the centre was 0.33 m on a shoulder-length style, against the head's 0.23 m with its
  /// ears); a bun or an afro makes the head frame too small by their height.
  double silhouette_head_top = 0.185;
  /// A source the user chose instead of the surest one that succeeds (none: chosen here). A chosen
  /// source that fails is an error, not a fallback.
  std::optional<HeadFrameSource> source;

  void Check() const;
};

/// What the head frame may also be found from when the face is seen too little (issue 21).
struct HeadFrameEvidence {
  const std::vector<std::array<double, 3>>* sparse_points = nullptr;  // COLMAP's points, model frame (scale of a single view).
  const std::vector<cv::Mat>* masks = nullptr;   // Person masks (CV_8U) per camera of the rig (silhouette scale).
  const std::vector<cv::Mat>* images = nullptr;  // BGR frames per camera of the rig (skin, for the face's direction).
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
  HeadFrameSource source = HeadFrameSource::kTriangulated;
  /// Empty for a triangulated frame; otherwise what it rests on and how sure it is, for the user.
  std::string warning;
  int frames_with_landmarks = 0;        // Registered frames whose landmarks were used.
  /// kSilhouette: the face's direction is the loosely fitting landmarks' (replace_loose_fit), not
  /// from skin.
  bool face_direction_from_landmarks = false;
  double reprojection_rms = 0;          // kReprojected: the generic head's landmarks against the detections, pixels.
  int isolated_faces_dropped = 0;       // Faces left out as isolated views (isolated_face_gap).
  Similarity model_to_head;             // Structure-from-motion frame to head frame.
  CameraRig cameras;                    // In the head frame.
  std::vector<int> landmark_ids;        // dlib numbers of the landmarks used.
  std::vector<std::array<double, 3>> landmarks;  // Their triangulated positions, head frame.
  double landmark_rms = 0;              // Residual to the generic head's landmarks, metres.
  double replaced_landmark_rms = 0;     // The loose triangulation's, where replace_loose_fit replaced it (else 0).
  double cranium_on_person = -1;        // CraniumOnPersonMasks of the landmarks' frame where it was checked (else -1).
  double replaced_cranium_on_person = -1;  // The replaced triangulation's, where it was checked (else -1).
  double levelling_degrees = 0;         // Rotation applied by the levelling (0: none).
  std::vector<double> azimuths;         // Per camera of `cameras`, radians: atan2(x, z) of the centre about the head centre.
  double azimuth_min = 0, azimuth_max = 0;
  /// [R1, R2] and [R3, R4] of the paper, radians.
  std::array<double, 4> confident_ranges{};
};

/// `faces` per camera of `rig` (same order). When too few landmarks triangulate and
/// `options.few_faces` is on, the frame is found from `evidence` instead (HeadAlignment::source
/// and ::warning say how); `landmarks` is then empty. Throws ValueError naming the shortfall when
/// that too is impossible ("the face was found in N frames ...").
HeadAlignment AlignToHead(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, const std::vector<Landmark>& generic_landmarks,
                          const HeadAlignmentOptions& options, const HeadFrameEvidence& evidence = {});

/// The share of the generic head's cranium (an ellipsoid about the procedural head's skull), placed
/// by `cameras` (a rig in the head frame), that falls on the person masks (CV_8U, one per camera;
/// an empty one is skipped): per camera, of the surface points it sees inside its frame; the mean
/// over the cameras. Nothing when no camera sees any of it.
std::optional<double> CraniumOnPersonMasks(const CameraRig& cameras, const std::vector<cv::Mat>& masks);

/// The paper's view confidence of a point at azimuth `gamma` (radians): 1 inside the confident
/// ranges, falling as a Gaussian of sigma pi/18 with the angle to the nearest range outside them.
double ViewConfidence(const std::array<double, 4>& confident_ranges, double gamma);

/// Azimuth about the head centre, radians: 0 in front (+z), positive towards +x.
double HeadAzimuth(const std::array<double, 3>& p);

/// The faces of `faces` (one entry per camera of `rig`) with those of isolated views left out:
/// the registered views with a face, ordered by their azimuth about where the cameras aim (about
/// the normal to the cameras' x axes, or their mean up), split where consecutive ones lie more
/// than `gap_degrees` (or three times the median step between the registered views' azimuths,
/// where that is more) apart; only the group with the most faces is kept (all where two tie).
/// A frontal detector finds a face over one arc of views about the front, so a few views far
/// round from that arc hold something else (HeadAlignmentOptions::isolated_face_gap).
/// `dropped`: how many were left out. Nothing is left out when the cameras' aim is undefined.
std::vector<std::optional<FaceDetection>> DropIsolatedFaces(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, double gap_degrees,
                                                            int* dropped = nullptr);

/// Where the face points when no face was found, from where skin is seen about the head centre
/// (the no-face head frame's rule), in the head frame of `cameras`: `azimuth` as HeadAzimuth
/// measures it (0: the head frame's own +z). Skin is the YCrCb box on the person (`masks`, CV_8U
/// per camera) where the hair network's probability (`hair`, CV_32F per camera) is at most 0.3:
/// the network tells light tips from skin, which the crown's colours that stage A has to go by do
/// not. `from_skin` false: no skin was seen (the face away from every camera); `clear`: no
/// direction more than 45 degrees away scores within 80% of it.
struct FaceDirection {
  double azimuth = 0;
  bool from_skin = false, clear = false;
};
FaceDirection FaceDirectionFromSkin(const CameraRig& cameras, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& images,
                                    const std::vector<cv::Mat>& hair);

}  // namespace hair
