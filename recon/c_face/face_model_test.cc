#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/c_face/face_model.h"
#include "recon/c_face/head_fit.h"
#include "recon/c_face/head_texture.h"

namespace hair {
namespace {

Similarity MakePose(double yaw_degrees, double pitch_degrees, double scale, std::array<double, 3> shift) {
  // Rotation about the head centre: p' = s R (p - c) + c + shift.
  const double a = yaw_degrees * std::numbers::pi / 180, b = pitch_degrees * std::numbers::pi / 180;
  const double ry[9] = {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)};
  const double rx[9] = {1, 0, 0, 0, std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b)};
  Similarity s;
  s.scale = scale;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += ry[3 * r + k] * rx[3 * k + c];
      s.rotation[std::size_t(3 * r + c)] = v;
    }
  for (int r = 0; r < 3; ++r) {
    double rc = 0;
    for (int k = 0; k < 3; ++k) rc += s.rotation[std::size_t(3 * r + k)] * kHeadCentre[std::size_t(k)];
    s.translation[std::size_t(r)] = kHeadCentre[std::size_t(r)] - scale * rc + shift[std::size_t(r)];
  }
  return s;
}

// The face landmarks stage A triangulates: the inner face (dlib 17 to 67) and the jaw line.
void Observe(const std::vector<Landmark>& head, const Similarity& pose, std::vector<int>* ids, std::vector<std::array<double, 3>>* points) {
  const auto placed = PlacedLandmarks(head, pose);
  for (std::size_t i = 0; i < head.size(); ++i) {
    ids->push_back(head[i].dlib_index);
    points->push_back(placed[i]);
  }
}

double MaxDistance(const std::vector<std::array<double, 3>>& a, const std::vector<std::array<double, 3>>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::hypot(a[i][0] - b[i][0], a[i][1] - b[i][1], a[i][2] - b[i][2]));
  return worst;
}

TEST(HeadFit, RecoversASimilarityOfTheGenericHead) {
  const Similarity truth = MakePose(6, -4, 1.06, {0.004, -0.003, 0.005});
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  Observe(ProceduralHeadLandmarks(HeadShape()), truth, &ids, &points);
  HeadFitOptions options;
  options.fit_rotation = true;
  options.num_roots = 500;
  options.voxel_size = 0.005;
  const HeadFit fit = FitHead(ids, points, options);
  EXPECT_EQ(fit.landmarks_used, 66u);
  EXPECT_GT(fit.rms_generic, 0.005);
  // Exact data: the fit comes back to the landmarks within a fraction of a millimetre, the shape
  // stays the generic head's and the pose is the true one.
  EXPECT_LT(fit.rms_fitted, 0.0003);
  EXPECT_NEAR(fit.pose.scale, 1.06, 0.01);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(fit.pose.rotation[std::size_t(k)], truth.rotation[std::size_t(k)], 0.01) << k;
  EXPECT_NEAR(fit.shape.width, 1.0, 0.03);
  EXPECT_NEAR(fit.shape.height, 1.0, 0.03);
  // The placed mesh sits where the pose puts the generic head: its landmarks are the observed ones.
  std::vector<std::array<double, 3>> fitted;
  for (const Landmark& l : fit.landmarks) fitted.push_back({l.position[0], l.position[1], l.position[2]});
  EXPECT_LT(MaxDistance(fitted, points), 0.001);
  EXPECT_EQ(fit.roots.size(), 3u * 500u);
  // By default the rotation is stage A's levelled head frame's, kept: only scale, position and
  // shape follow the landmarks.
  options.fit_rotation = false;
  const HeadFit kept = FitHead(ids, points, options);
  for (int k = 0; k < 9; ++k) EXPECT_DOUBLE_EQ(kept.pose.rotation[std::size_t(k)], Similarity().rotation[std::size_t(k)]) << k;
  EXPECT_LT(kept.rms_fitted, fit.rms_generic);
}

// The refined head frame: the similarity a fit implies, and the fit moved into another frame.
TEST(HeadFit, TheImpliedHeadFrameIsTheSimilarityOfTheFaceAndMovesWithTheFit) {
  const Similarity truth = MakePose(5, -3, 1.04, {0.006, -0.004, 0.003});
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  Observe(ProceduralHeadLandmarks(HeadShape()), truth, &ids, &points);
  HeadFitOptions options;
  options.fit_rotation = true;
  options.fit_shape = false;
  options.num_roots = 100;
  options.voxel_size = 0.005;
  const HeadFit fit = FitHead(ids, points, options);
  const Similarity implied = ImpliedHeadFrame(fit);
  const std::array<double, 3> p{0.05, 1.8, -0.07};
  const auto expect_same = [&](const Similarity& a, const Similarity& b, double tolerance) {
    const auto pa = a.Apply(p), pb = b.Apply(p);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(pa[std::size_t(k)], pb[std::size_t(k)], tolerance) << k;
  };
  expect_same(implied, truth, 2e-4);
  expect_same(Compose(implied.Inverse(), implied), Similarity(), 1e-12);
  // Moved by m, the fit implies m o (what it implied), and its mesh and roots moved with it.
  const Similarity m = MakePose(-20, 10, 0.9, {0.1, -0.2, 0.05});
  const HeadFit moved = MovedHeadFit(fit, m);
  expect_same(ImpliedHeadFrame(moved), Compose(m, implied), 1e-5);
  expect_same(moved.pose, Compose(m, fit.pose), 1e-12);
  const auto v = m.Apply(std::array<double, 3>{fit.mesh.vertices[0], fit.mesh.vertices[1], fit.mesh.vertices[2]});
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(moved.mesh.vertices[std::size_t(k)], v[std::size_t(k)], 1e-5);
  double normal_length = 0;
  for (int k = 0; k < 3; ++k) normal_length += moved.root_normals[std::size_t(k)] * moved.root_normals[std::size_t(k)];
  EXPECT_NEAR(normal_length, 1.0, 1e-4);
}

// head_fit.json, what a rerun reads back: the same fit and head again, and a clear FormatError
// for a file that is not one.
TEST(HeadFit, HeadFitJsonGivesTheSameHeadBackAndRefusesWhatIsNotOne) {
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  HeadShape shape;
  shape.width = 1.05, shape.chin = 0.95;
  Observe(ProceduralHeadLandmarks(shape), MakePose(3, 2, 1.02, {0.002, 0.001, -0.003}), &ids, &points);
  HeadFitOptions options;
  options.num_roots = 100;
  options.voxel_size = 0.005;
  const HeadFit fit = FitHead(ids, points, options);
  const nlohmann::json written = nlohmann::json::parse(HeadFitToJson(fit).dump());
  HeadFit read = HeadFitFromJson(written, "head_fit.json");
  BuildFittedHead(read, options);
  EXPECT_EQ(read.mesh.vertices, fit.mesh.vertices);
  EXPECT_EQ(read.roots, fit.roots);
  EXPECT_DOUBLE_EQ(read.rms_fitted, fit.rms_fitted);
  EXPECT_EQ(read.landmarks_used, fit.landmarks_used);
  const auto refused = [](nlohmann::json j) {
    try {
      HeadFitFromJson(j, "head_fit.json");
    } catch (const FormatError& e) {
      return std::string(e.what()).find("head_fit.json") != std::string::npos;
    }
    return false;
  };
  nlohmann::json j = written;
  j["format"] = "something else";
  EXPECT_TRUE(refused(j));
  j = written;
  j["shape"].erase("jaw");
  EXPECT_TRUE(refused(j));
  j = written;
  j["shape"]["width"] = 7.0;  // Out of HeadShape's range.
  EXPECT_TRUE(refused(j));
  j = written;
  j["pose"]["scale"] = -1.0;
  EXPECT_TRUE(refused(j));
  j = written;
  j["pose"]["rotation"] = "none";
  EXPECT_TRUE(refused(j));
  j = written;
  j["pose"]["rotation"] = {2, 0, 0, 0, 1, 0, 0, 0, 1};
  EXPECT_TRUE(refused(j));
  EXPECT_TRUE(refused(nlohmann::json::array()));
}

TEST(HeadFit, FitsTheShapeOfAWiderShorterHeadFromItsLandmarks) {
  HeadShape shape;
  shape.width = 1.12, shape.height = 0.92, shape.jaw = 1.08;
  const Similarity truth = MakePose(-5, 3, 0.97, {-0.002, 0.004, 0.0});
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  Observe(ProceduralHeadLandmarks(shape), truth, &ids, &points);
  HeadFitOptions options;
  options.fit_rotation = true;
  options.num_roots = 500;
  options.voxel_size = 0.005;
  const HeadFit similarity_only = [&] {
    HeadFitOptions o = options;
    o.fit_shape = false;
    return FitHead(ids, points, o);
  }();
  const HeadFit fit = FitHead(ids, points, options);
  // A similarity alone leaves millimetres (measured 6.4 mm RMS); the shape factors take it away
  // (measured 0.03 mm). The factors trade with the scale (width 1.098, height 0.902 and jaw 1.079,
  // with the scale the fit chose, meet these landmarks as well as the truth), so only their direction is
  // asserted.
  EXPECT_GT(similarity_only.rms_fitted, 0.003);
  EXPECT_LT(fit.rms_fitted, 0.001);
  EXPECT_GT(fit.shape.width, 1.03);
  EXPECT_LT(fit.shape.height, 0.98);
}

TEST(HeadFit, TooFewLandmarksIsAValueErrorNoisyOnesAreToleratedByTheLoss) {
  const std::vector<Landmark> generic = ProceduralHeadLandmarks(HeadShape());
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  Observe(generic, Similarity(), &ids, &points);
  HeadFitOptions options;
  options.num_roots = 200;
  options.voxel_size = 0.005;
  EXPECT_THROW(FitHead({ids.begin(), ids.begin() + 5}, {points.begin(), points.begin() + 5}, options), ValueError);
  EXPECT_THROW(FitHead({999, 998, 997, 996, 995, 994, 993}, std::vector<std::array<double, 3>>(7), options), ValueError);
  // Five landmarks 3 cm off (a detector's gross mistakes): the fit keeps to the others, the head
  // centre within a few millimetres of where it was (measured 0.9 mm, scale 1.0035).
  for (int i = 0; i < 5; ++i) points[std::size_t(20 + 7 * i)][2] += 0.03;
  const HeadFit fit = FitHead(ids, points, options);
  const auto centre = fit.pose.Apply(kHeadCentre);
  EXPECT_NEAR(fit.pose.scale, 1.0, 0.02);
  EXPECT_NEAR(centre[2], kHeadCentre[2], 0.004);
}

// The skin's second step: a head of another face shape (a narrower jaw, a longer chin, a flatter
// forehead) seen by exact depth maps from a 120-degree arc, with landmarks biased as a
// detector's are. The landmarks alone leave the face millimetres
// off; with the skin it comes within a millimetre or so.
struct SkinScene {
  HeadShape shape;
  Similarity pose;
  CameraRig rig;
  std::vector<cv::Mat> depths;
  std::vector<int> ids;
  std::vector<std::array<double, 3>> landmarks;

  SkinObservations Observations() const {
    SkinObservations skin;
    skin.rig = &rig;
    skin.depths = &depths;
    return skin;
  }
};

SkinScene MakeSkinScene(double yaw_degrees = 0, double pitch_degrees = 0) {
  SkinScene s;
  s.shape.jaw = 0.9, s.shape.chin = 1.1, s.shape.forehead = 0.9;
  s.pose = MakePose(yaw_degrees, pitch_degrees, 1.03, {0.003, -0.002, 0.004});
  ProceduralHeadOptions head_options;
  head_options.shape = s.shape;
  head_options.voxel_size = 0.004;
  head_options.num_roots = 10;
  TriangleMesh mesh = BuildProceduralHead(head_options).mesh;
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto p = s.pose.Apply(std::array<double, 3>{mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]});
    for (int k = 0; k < 3; ++k) mesh.vertices[3 * v + std::size_t(k)] = float(p[std::size_t(k)]);
  }
  s.rig.intrinsics = {240, 240, 320, 320, 119.5, 119.5};
  for (int i = 0; i < 9; ++i) {
    const double a = (-60.0 + 15.0 * i) * std::numbers::pi / 180;
    CameraFrame frame;
    frame.world_to_camera = LookAt({0.6 * std::sin(a), 1.70, 0.6 * std::cos(a)}, {0, 1.70, 0});
    s.rig.frames.push_back(frame);
  }
  for (std::size_t c = 0; c < s.rig.frames.size(); ++c) s.depths.push_back(RenderMeshDepth(s.rig, c, mesh));
  Observe(ProceduralHeadLandmarks(s.shape), s.pose, &s.ids, &s.landmarks);
  // A detector's biases: the jaw line 8 mm wider than the face's outline, the inner face 5 mm in
  // front of the skin, and 3 mm of scatter.
  for (std::size_t i = 0; i < s.landmarks.size(); ++i) {
    auto& l = s.landmarks[i];
    if (s.ids[i] < 17) l[0] += l[0] > 0 ? 0.008 : -0.008;
    else l[2] += 0.005;
    for (int k = 0; k < 3; ++k) l[std::size_t(k)] += 0.003 * std::sin(1.7 * double(i) + 2.1 * k);
  }
  return s;
}

// Mean distance of the fitted mesh's face (in front of the ears, above the neck) to the truth.
double FaceError(const HeadFit& fit, const SkinScene& s) {
  double sum = 0;
  int n = 0;
  for (std::size_t v = 0; v < fit.mesh.num_vertices(); ++v) {
    const std::array<double, 3> p{fit.mesh.vertices[3 * v], fit.mesh.vertices[3 * v + 1], fit.mesh.vertices[3 * v + 2]};
    // Back to the truth's canonical frame: q = R^T (p - t) / s.
    std::array<double, 3> q{};
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 3; ++j) q[std::size_t(k)] += s.pose.rotation[std::size_t(3 * j + k)] * (p[std::size_t(j)] - s.pose.translation[std::size_t(j)]);
      q[std::size_t(k)] /= s.pose.scale;
    }
    if (q[2] < 0.04 || q[1] < 1.6) continue;
    sum += std::abs(HeadImplicitDistance(s.shape, q.data())) * s.pose.scale;
    ++n;
  }
  return n ? sum / n : 1.0;
}

TEST(HeadFit, TheSkinOfTheDepthMapsCorrectsNoisyLandmarksOnTheFace) {
  const SkinScene s = MakeSkinScene();
  HeadFitOptions options;
  options.num_roots = 200;
  options.voxel_size = 0.004;
  const SkinObservations skin = s.Observations();
  const HeadFit landmarks_only = FitHead(s.ids, s.landmarks, options);
  const HeadFit fit = FitHead(s.ids, s.landmarks, options, &skin);
  // Measured: 4.3 mm from the landmarks alone, 1.5 mm with the skin (4,600 cells; their RMS to
  // the head 4.6 -> 1.5 mm; the overall width stays as the widened jaw line put it).
  EXPECT_EQ(landmarks_only.skin_points, 0u);
  EXPECT_GT(fit.skin_points, 1000u);
  EXPECT_EQ(fit.skin_cloud.size(), fit.skin_points);
  EXPECT_GT(FaceError(landmarks_only, s), 0.002);
  EXPECT_LT(FaceError(fit, s), 0.5 * FaceError(landmarks_only, s));
  EXPECT_LT(FaceError(fit, s), 0.0025);
  EXPECT_LT(fit.skin_rms_refitted, 0.6 * fit.skin_rms_landmark_fit);
  EXPECT_NEAR(fit.pose.scale, 1.03, 0.02);
  // The non-rigid displacement takes what the factors cannot: exact depth brings the face within
  // a fraction of a millimetre (measured 0.16 mm, the skin's residual 1.5 -> 0.2 mm).
  options.skin.non_rigid = true;
  const HeadFit displaced = FitHead(s.ids, s.landmarks, options, &skin);
  EXPECT_GT(displaced.displacement_max, 0.0);
  EXPECT_LE(displaced.displacement_max, options.skin.max_displacement);
  EXPECT_LT(displaced.skin_rms_displaced, 0.5 * displaced.skin_rms_refitted);
  EXPECT_LT(FaceError(displaced, s), 0.5 * FaceError(fit, s));
}

// Stage A's frame 5 degrees off the head's (yaw and pitch): the landmark fit keeps that rotation
// (HeadFitOptions::fit_rotation is off), the skin turns the head back.
TEST(HeadFit, TheSkinRefitsTheRotationTheLandmarksKeep) {
  const SkinScene s = MakeSkinScene(4, -3);
  HeadFitOptions options;
  options.num_roots = 100;
  options.voxel_size = 0.004;
  const SkinObservations skin = s.Observations();
  const HeadFit landmarks_only = FitHead(s.ids, s.landmarks, options);
  const HeadFit fit = FitHead(s.ids, s.landmarks, options, &skin);
  const auto angle = [&](const Similarity& pose) {
    // The angle between the fit's rotation and the truth's: acos((trace(R_fit^T R_true) - 1) / 2).
    double trace = 0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) trace += pose.rotation[std::size_t(3 * r + c)] * s.pose.rotation[std::size_t(3 * r + c)];
    return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi;
  };
  EXPECT_NEAR(angle(landmarks_only.pose), 5.0, 0.2);
  // Measured 0.43 degrees; the face 1.3 mm from the truth, against 6.5 mm.
  EXPECT_LT(angle(fit.pose), 1.5);
  EXPECT_LT(FaceError(fit, s), 0.5 * FaceError(landmarks_only, s));
  // With the up held (refit_tilt off, as part C does where stage A levelled its frame), the skin
  // turns the head about the vertical alone: it finds the 4 degrees of turn and leaves the
  // 3 of tilt it may not touch.
  options.skin.refit_tilt = false;
  const HeadFit turned = FitHead(s.ids, s.landmarks, options, &skin);
  EXPECT_NEAR(turned.pose.rotation[1], 0.0, 1e-9);
  EXPECT_NEAR(turned.pose.rotation[4], 1.0, 1e-9);
  EXPECT_NEAR(turned.pose.rotation[7], 0.0, 1e-9);
  const double yaw = std::atan2(turned.pose.rotation[2], turned.pose.rotation[0]) * 180 / std::numbers::pi;
  EXPECT_NEAR(yaw, 4.0, 1.0);
  EXPECT_NEAR(angle(turned.pose), 3.0, 0.5);
  options.skin.refit_rotation = false;
  EXPECT_NEAR(angle(FitHead(s.ids, s.landmarks, options, &skin).pose), 5.0, 0.2);
}

// Part C holds stage A's up where the cameras' arc levelled it, and only there.
TEST(FaceModel, TheSkinKeepsTheUpThatTheCamerasArcLevelled) {
  FaceModelOptions options;
  HeadAlignment levelled, unlevelled;
  levelled.levelling_degrees = 2.5;
  EXPECT_FALSE(HeadFitOptionsFor(options, levelled).skin.refit_tilt);
  EXPECT_TRUE(HeadFitOptionsFor(options, unlevelled).skin.refit_tilt);
  EXPECT_TRUE(HeadFitOptionsFor(options, levelled).skin.refit_rotation);
  options.keep_levelled_up = false;
  EXPECT_TRUE(HeadFitOptionsFor(options, levelled).skin.refit_tilt);
  // The choice is among the fit's inputs, so a rerun with the other choice fits again.
  EXPECT_NE(HeadFitOptionsFor(FaceModelOptions(), levelled).ToJson(), HeadFitOptionsFor(options, levelled).ToJson());
}

double DegreesBetween(const Similarity& a, const Similarity& b) {
  double trace = 0;
  for (std::size_t k = 0; k < 9; ++k) trace += a.rotation[k] * b.rotation[k];
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi;
}

// A face's direction tens of degrees off (a few frames' fit, or a frame turned to misled
// landmarks): the fit starts from the generic head's landmarks at +z, while the skin is of a head
// looking 22 degrees towards +x. One start refines only near where it starts; the starts within
// +-30 degrees find the face, and a face that looks where the fit starts keeps that start.
TEST(HeadFit, StartsOverTurnsFindAFaceTensOfDegreesFromWhereTheFitStarts) {
  HeadFitOptions options;
  options.num_roots = 100;
  options.voxel_size = 0.006;
  options.skin.pixel_step = 6;  // A quarter of the skin: 20 fits in a few seconds.
  std::vector<int> ids;
  std::vector<std::array<double, 3>> generic;
  for (const Landmark& l : ProceduralHeadLandmarks(HeadShape())) {
    if (l.dlib_index < 17 || l.dlib_index > 67) continue;
    ids.push_back(l.dlib_index);
    generic.push_back({l.position[0], l.position[1], l.position[2]});
  }
  constexpr double kDegree = std::numbers::pi / 180;
  const SkinScene turned = MakeSkinScene(22, 0);
  const SkinObservations skin = turned.Observations();
  const HeadFit one = FitHead(ids, generic, options, &skin);
  const TurnedHeadFit searched = FitHeadOverTurns(ids, generic, options, skin, 0, 30 * kDegree, 7.5 * kDegree);
  // Measured: one start 23.8 degrees off (it does not move), the search 0.2; the scores 4.2 mm at
  // the start, 1.1 at 22.5 degrees, 1.9 at 15 and 30, 4.9 to 6.1 the other way.
  EXPECT_GT(DegreesBetween(one.pose, turned.pose), 10.0);
  EXPECT_LT(DegreesBetween(searched.fit.pose, turned.pose), 3.0);
  EXPECT_NEAR(searched.turn, 22.5 * kDegree, 1e-9);
  ASSERT_EQ(searched.tried.size(), 9u);  // 0, then -7.5, 7.5, -15, 15, ... 30.
  EXPECT_NEAR(searched.tried[1].first, -7.5 * kDegree, 1e-12);
  EXPECT_GT(searched.skin_points, 500u);
  for (const auto& [turn, score] : searched.tried) EXPECT_GE(score, searched.tried[6].second) << turn / kDegree;
  // Started at the right turn, one fit is the search's: FitHeadTurned fits in the turned frame.
  EXPECT_LT(DegreesBetween(FitHeadTurned(ids, generic, options, &skin, 22.5 * kDegree).pose, turned.pose), 3.0);
  // The face where the fit starts: the start stays.
  const SkinScene front = MakeSkinScene(0, 0);
  const SkinObservations front_skin = front.Observations();
  const TurnedHeadFit kept = FitHeadOverTurns(ids, generic, options, front_skin, 0, 30 * kDegree, 7.5 * kDegree);
  EXPECT_EQ(kept.turn, 0.0);
  EXPECT_LT(DegreesBetween(kept.fit.pose, front.pose), 1.5);
  EXPECT_THROW(FitHeadOverTurns(ids, generic, options, skin, 0, 30 * kDegree, 0), ValueError);
}

TEST(HeadFit, NoSkinOrMismatchedMapsLeaveTheLandmarkFitOrSayWhatIsWrong) {
  const SkinScene s = MakeSkinScene();
  HeadFitOptions options;
  options.num_roots = 100;
  options.voxel_size = 0.005;
  const HeadFit landmarks_only = FitHead(s.ids, s.landmarks, options);
  // Depth maps that see nothing (all hair, or all empty): the landmark fit, unchanged.
  std::vector<cv::Mat> hair;
  for (const cv::Mat& d : s.depths) hair.emplace_back(d.size(), CV_32F, cv::Scalar(1.0f));
  SkinObservations skin = s.Observations();
  skin.hair = &hair;
  const HeadFit all_hair = FitHead(s.ids, s.landmarks, options, &skin);
  EXPECT_EQ(all_hair.skin_points, 0u);
  EXPECT_DOUBLE_EQ(all_hair.pose.scale, landmarks_only.pose.scale);
  const std::vector<cv::Mat> empty(s.depths.size());
  skin.hair = nullptr;
  skin.depths = &empty;
  EXPECT_EQ(FitHead(s.ids, s.landmarks, options, &skin).skin_points, 0u);
  // Maps of another size, or fewer than the cameras: a ValueError that says so.
  std::vector<cv::Mat> small;
  for (const cv::Mat& d : s.depths) small.emplace_back(d.rows / 2, d.cols / 2, CV_32F, cv::Scalar(0.6f));
  skin.depths = &small;
  EXPECT_THROW(FitHead(s.ids, s.landmarks, options, &skin), ValueError);
  const std::vector<cv::Mat> few(s.depths.begin(), s.depths.begin() + 3);
  skin.depths = &few;
  EXPECT_THROW(FitHead(s.ids, s.landmarks, options, &skin), ValueError);
  options.skin.cell = 0;
  EXPECT_THROW(options.Check(), ValueError);
}

// Cameras all round a mesh, each frame one flat colour: every seen texel takes that colour, hair
// and occlusion leave texels unseen, and the unseen take the seen mean.
TEST(HeadTexture, SeenTexelsTakeTheFramesColourHairAndDepthHideThem) {
  HeadFitOptions fit_options;
  fit_options.num_roots = 100;
  fit_options.voxel_size = 0.006;
  std::vector<int> ids;
  std::vector<std::array<double, 3>> points;
  Observe(ProceduralHeadLandmarks(HeadShape()), Similarity(), &ids, &points);
  const HeadFit fit = FitHead(ids, points, fit_options);
  CameraRig rig;
  rig.intrinsics = {160, 160, 200, 200, 79.5, 79.5};
  std::vector<cv::Mat> images, hair, depths;
  for (int i = 0; i < 8; ++i) {
    const double a = 2 * std::numbers::pi * i / 8;
    CameraFrame frame;
    frame.world_to_camera = LookAt({0.7 * std::sin(a), 1.72, 0.7 * std::cos(a)}, {0, 1.72, 0});
    rig.frames.push_back(frame);
    images.emplace_back(160, 160, CV_8UC3, cv::Scalar(90, 120, 200));  // BGR: a skin-like (200, 120, 90).
    cv::Mat h(160, 160, CV_32F, cv::Scalar(0));
    h(cv::Rect(0, 0, 160, 40)).setTo(1.0f);  // The top quarter of every frame is hair.
    hair.push_back(h);
    depths.emplace_back();
  }
  HeadTextureOptions options;
  options.width = 256, options.height = 128, options.frame_step = 1;
  HeadTexture t = TextureHead(fit.mesh, kHeadCentre, rig, images, hair, depths, {}, options);
  EXPECT_EQ(t.frames_used, 8u);
  EXPECT_GT(t.seen_fraction, 0.3);
  EXPECT_LT(t.seen_fraction, 0.95);  // The hair band and the top of the head are not seen.
  EXPECT_NEAR(cv::mean(t.atlas)[2], 200, 3);  // Seen and unseen alike: the seen colour.
  EXPECT_NEAR(cv::mean(t.atlas)[1], 120, 3);
  EXPECT_EQ(t.corner_uv.size(), 6 * fit.mesh.num_faces());
  EXPECT_EQ(t.vertex_rgb.size(), 3 * fit.mesh.num_vertices());
  // Person masks empty in all frames but the first: only what the front camera faces is seen
  // (measured 0.28 of the 0.88 all eight see), and with every mask empty nothing.
  std::vector<cv::Mat> person(8);
  for (cv::Mat& m : person) m = cv::Mat(160, 160, CV_8U, cv::Scalar(0));
  EXPECT_EQ(TextureHead(fit.mesh, kHeadCentre, rig, images, hair, depths, person, options).seen_fraction, 0.0);
  person[0].setTo(255);
  EXPECT_LT(TextureHead(fit.mesh, kHeadCentre, rig, images, hair, depths, person, options).seen_fraction, 0.5 * t.seen_fraction);
  // Depth maps nearer than the head everywhere: every point is behind what the frames saw.
  for (int i = 0; i < 8; ++i) depths[std::size_t(i)] = cv::Mat(160, 160, CV_32F, cv::Scalar(0.3f));
  t = TextureHead(fit.mesh, kHeadCentre, rig, images, hair, depths, {}, options);
  EXPECT_EQ(t.seen_fraction, 0.0);
  EXPECT_THROW(TextureHead(fit.mesh, kHeadCentre, rig, {images.begin(), images.begin() + 3}, hair, depths, {}, options), ValueError);
  EXPECT_THROW(TextureHead(fit.mesh, kHeadCentre, rig, images, hair, depths, {person.begin(), person.begin() + 2}, options), ValueError);
}

}  // namespace
}  // namespace hair
