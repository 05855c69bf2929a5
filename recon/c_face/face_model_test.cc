#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>

#include "base/errors.h"
#include "formats/camera_geometry.h"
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
