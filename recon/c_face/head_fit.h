// Part C of the paper ("Face Model", issue 19), first step: the generic head fitted to the run.
// The paper fits a morphable face model to the frontal frame; no face model with an open licence
// is in Debian, so the project's own generic head (synth/procedural_head.h: 66 landmarks, 7
// shape factors) takes its place. A similarity (about the head centre) and the shape factors are
// fitted to the landmarks stage A triangulated, by Ceres (numeric derivatives through the
// landmarks' placement on the head's implicit surface; a Huber loss on each landmark's distance;
// a prior that keeps each factor near 1, since 49 points on the front of a face say little about
// the back of the head). Where the frames' depth maps are given, a second step: the skin they see
// (face, ears, neck: the person and not hair, facing the camera) as points near that head, the
// rotation, scale, position and the face's shape factors fitted again to the landmarks and those
// points together; optionally (off by default, see SkinFitOptions::non_rigid) a non-rigid displacement
// along the surface normal (a smooth field of radial basis functions, landmarks as constraints,
// zero where nothing is seen) towards the points. The head of the fitted shape is then built,
// placed and displaced.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "formats/cameras.h"

#include "formats/mesh.h"
#include "recon/a_head_shape/head_alignment.h"
#include "synth/procedural_head.h"

namespace hair {

/// The fit's second step: the skin the depth maps see.
struct SkinFitOptions {
  bool enabled = true;
  /// Every n-th camera, every n-th pixel of its rows and columns.
  int frame_step = 2;
  int pixel_step = 3;
  /// A pixel whose hair probability is above this is not skin.
  float max_hair_probability = 0.3f;
  /// A depth point counts when it lies within this of the landmark fit's head, metres, and the
  /// head's normal there faces the camera by at least this cosine (grazing depth is poor).
  double max_distance = 0.015;
  double min_facing = 0.4;
  /// The points are averaged per cube of this side, metres, so that each stands for one patch of
  /// skin (neighbouring pixels and frames see the same patch: they are not independent).
  double cell = 0.005;
  /// At least this many cells, or the step is skipped with the landmark fit kept.
  int min_points = 100;
  /// A point's distance noise, metres (the landmarks': 8 mm, see shape_prior): each point weighs
  /// (0.008 / point_sigma)^2 landmarks. Huber loss beyond robust_scale.
  double point_sigma = 0.004;
  double robust_scale = 0.004;
  /// With the skin, the head's overall width, height and depth are fitted again as well. Off: they
  /// stay as the landmarks put them, and the skin refits the similarity and the face's factors
  /// (forehead, jaw, chin, neck). The skin is the front and sides of the face and the neck; refitting the
  /// overall factors to it extrapolates the back of the head (measured, benchmarks/RESULTS.md:
  /// the whole head 6.3 -> 7.6 mm on the heads set, where holding them gives 6.1).
  bool refit_overall_shape = false;
  /// With the skin, the scale is fitted again as well (false: it stays as the landmarks put it).
  bool refit_scale = true;
  /// With the skin, the rotation is fitted as well, although HeadFitOptions::fit_rotation keeps it
  /// from the landmarks alone: thousands of skin patches over the face and its sides hold the
  /// rotation where 40 to 49 biased landmarks tilt it (measured, benchmarks/RESULTS.md: the head
  /// frame's rotation error 3.9 -> 1.9 degrees on the benchmark, 2.4 -> 1.2 on the heads set).
  bool refit_rotation = true;
  /// With refit_rotation, the rotation's tilt and roll are refitted as well as its turn about the
  /// head frame's vertical. false: the turn alone, the up kept from the start (part C does so
  /// where stage A levelled its frame with the cameras' arc: FaceModelOptions::keep_levelled_up).
  bool refit_tilt = true;
  /// The points' errors are correlated over the skin (a depth map's bias is smooth), so together
  /// they count as at most this many independent points: each point's weight is scaled by
  /// sqrt(effective_points / points) when there are more.
  double effective_points = 100;
  /// Where a depth map is the hull's own depth within this, metres, the photo-consistency did not
  /// confirm it: the hull only bounds the surface from outside, and the pixel is left out.
  double hull_tolerance = 0.0005;
  /// The non-rigid displacement: Gaussian radial basis functions of this radius, metres, centred
  /// on the head's surface at this spacing; a zero-mean prior on each of `displacement_sigma`
  /// metres keeps the unseen head where the parametric fit put it; never more than
  /// max_displacement. Off by default: the depth maps' errors on skin are smooth biases of 2 to
  /// 8 mm (measured against the renderer's truth), which the displacement follows; it made the
  /// face worse on both scene sets (2.6 -> 3.0 and 2.4 -> 3.0 mm).
  bool non_rigid = false;
  double rbf_spacing = 0.02;
  double rbf_radius = 0.02;
  double displacement_sigma = 0.004;
  double max_displacement = 0.015;

  void Check() const;
  nlohmann::json ToJson() const;
};

/// What the frames see of the skin, per camera of `rig`: depth maps (CV_32F camera z, metres, 0:
/// none), hair probabilities (CV_32F, or empty: none) and person masks (CV_8U, 0 off the person,
/// or empty: none). The vectors are empty or one per camera.
struct SkinObservations {
  const CameraRig* rig = nullptr;
  const std::vector<cv::Mat>* depths = nullptr;
  const std::vector<cv::Mat>* hair = nullptr;
  const std::vector<cv::Mat>* person = nullptr;
  /// The visual hull (head frame), or none: then every depth pixel counts.
  const TriangleMesh* hull = nullptr;
};

struct HeadFitOptions {
  /// Fit the 7 shape factors as well as the similarity (false: the similarity only).
  bool fit_shape = true;
  /// Fit the rotation too. Off by default: stage A's head frame is the landmarks' similarity
  /// levelled with the camera arc, because landmarks tilt a fit by several degrees (the
  /// detector's biases over a 10 cm face); fitting the rotation to them again undoes that
  /// (measured on the 12 benchmark scenes: the head frame's rotation error 3.9 -> 8.6 degrees).
  bool fit_rotation = false;
  /// The prior's weight, metres of residual per unit of factor: a Gaussian prior of 0.08 on each
  /// factor (heads vary by 5 to 8% in width, height and depth) against landmarks triangulated to
  /// about 8 mm (stage A's landmark RMS on the rendered scenes) gives 0.008 / 0.08 = 0.1: a factor
  /// 0.1 from 1 then costs as much as one landmark 1 cm off.
  double shape_prior = 0.1;
  /// The factors stay in [1 - range, 1 + range].
  double shape_range = 0.3;
  /// Huber loss scale on a landmark's distance, metres: beyond it a landmark counts linearly.
  double robust_scale = 0.006;
  /// The scale stays in [1 / max_scale, max_scale] (the head frame already has the scale of the
  /// generic head's landmarks).
  double max_scale = 1.3;
  /// The fitted head's mesh: level-set voxel, metres, and scalp roots.
  double voxel_size = 0.0025;
  int num_roots = 10'000;
  SkinFitOptions skin;

  /// Throws ValueError on a value out of range.
  void Check() const;
  nlohmann::json ToJson() const;
};

struct HeadFit {
  HeadShape shape;                 // The fitted factors.
  Similarity pose;                 // The fitted head's canonical frame to the head frame.
  ProceduralHead head;             // The head of `shape`, canonical frame.
  TriangleMesh mesh;               // `head.mesh` placed by `pose` (head frame).
  std::vector<float> roots, root_normals;  // The scalp roots and normals, placed.
  std::vector<Landmark> landmarks;         // The fitted head's 66, placed.
  std::size_t landmarks_used = 0;
  /// RMS distance of the triangulated landmarks to the generic head's (before) and the fitted
  /// head's (after), metres; and the fit's iterations.
  double rms_generic = 0, rms_fitted = 0;
  int iterations = 0;
  /// The second step: the skin points (cells) used; their RMS distance to the landmark fit's head,
  /// to the refitted parametric head and to the displaced head, metres; their mean signed
  /// distance to the refitted head (positive: outside, as the hull's depth would be); the
  /// displacement's RMS and largest size over the mesh, metres.
  std::size_t skin_points = 0;
  std::vector<std::array<double, 3>> skin_cloud;  // Those points (head frame).
  double skin_rms_landmark_fit = 0, skin_rms_refitted = 0, skin_rms_displaced = 0, skin_signed_mean = 0;
  double displacement_rms = 0, displacement_max = 0;
  double seconds_fit = 0, seconds_build = 0;
};

/// Fits the generic head to `landmarks` (dlib numbers `ids`, head frame, metres) and, where
/// `skin` is given and options.skin.enabled, to the skin its depth maps see. Throws ValueError
/// with fewer than 6 landmarks that the generic head has, or on observations whose sizes do not
/// match the rig; too little skin is no error (HeadFit::skin_points says how much was used).
HeadFit FitHead(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                const SkinObservations* skin = nullptr);

/// The head of `fit.shape` built, and it, its scalp roots and its landmarks placed by `fit.pose`:
/// what FitHead does after the fit (before the non-rigid displacement), and what a rerun does with
/// a fit it reads back.
void BuildFittedHead(HeadFit& fit, const HeadFitOptions& options);

/// head_fit.json: the fit's shape, pose and numbers, all a rerun needs to build the head again.
nlohmann::json HeadFitToJson(const HeadFit& fit);
/// Its reader; throws FormatError naming `source` and what is wrong. The head is not built.
HeadFit HeadFitFromJson(const nlohmann::json& json, const std::string& source);

/// The skin points of `skin` near the head of `shape` placed by `pose` (the fit's second step's
/// data, for tests and measures): cell means, head frame, metres.
std::vector<std::array<double, 3>> GatherSkinPoints(const SkinObservations& skin, const HeadShape& shape, const Similarity& pose,
                                                    const SkinFitOptions& options);

/// How well `fit`'s head lies on `cloud` (head frame points, metres): the mean over the points of
/// their distance to the head, each capped at `cap` metres (skin that is not this head's, or
/// depth gone wrong, costs the same whatever the pose). Lower is better; 0 for an empty cloud.
double SkinDistanceScore(const HeadFit& fit, const std::vector<std::array<double, 3>>& cloud, double cap);

/// The similarity that turns the head frame by `turn` radians about the vertical through the head
/// centre (kHeadCentre); a face looking `turn` from +z (towards +x for a positive turn) then looks
/// along +z.
Similarity TurnAboutHeadCentre(double turn);

/// FitHead with the head frame turned by TurnAboutHeadCentre(turn) (cameras and hull with it), so
/// that `landmarks` (in the turned frame) and the fit's start sit on a face looking `turn` from
/// +z; the fit is moved back into the head frame.
HeadFit FitHeadTurned(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                      const SkinObservations* skin, double turn);

/// FitHeadTurned from `turn` and from each turn within +-`range` of it in steps of `step`
/// (radians): the skin fit refines a face's direction only within about 10 degrees of where it
/// starts, so a direction tens of degrees off needs several starts. The fit whose head lies
/// closest to the skin near the generic head (SkinDistanceScore, capped at 1 cm, over the cells
/// within 4 cm of it as the head frame places it) wins, on a tie the smaller turn; where the best
/// lies at the range's end, the start's fit (the score then falls as the head turns towards
/// where a one-sided arc of cameras sees more skin, not to a face). Throws as FitHead.
struct TurnedHeadFit {
  HeadFit fit;
  double turn = 0;                                 // Radians: the winner's start.
  std::vector<std::pair<double, double>> tried;   // (turn radians, score metres), in the order tried.
  std::size_t skin_points = 0;                     // The cells scored.
  bool best_at_range_end = false;                  // The best score at the range's end: the start kept.
};
TurnedHeadFit FitHeadOverTurns(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                               const SkinObservations& skin, double turn, double range, double step);

/// The head frame the fitted head implies: the similarity from the generic head's 66 landmarks
/// (canonical frame) to the fitted head's (head frame). Part D works in it, so that the database's
/// styles, which sit on the generic head, sit on the person's face.
Similarity ImpliedHeadFrame(const HeadFit& fit);

/// `fit` with everything it placed (mesh, roots, landmarks, skin points, pose) moved by `move`.
HeadFit MovedHeadFit(const HeadFit& fit, const Similarity& move);

/// The generic head's landmark positions moved by `pose` (for the fit and its tests).
std::vector<std::array<double, 3>> PlacedLandmarks(const std::vector<Landmark>& canonical, const Similarity& pose);

}  // namespace hair
