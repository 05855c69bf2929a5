// Unit tests of stage B's parts: orientation maps, 2D tracing, lifting, direction, merging,
// segmentation and the accuracy scores; and the segmentation on the real labelled photos of
// ../shared/data/hair_masks when they are there.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "formats/cameras.h"
#include "recon/face_landmarks.h"
#include "recon/hair_accuracy.h"
#include "recon/hair_segmentation.h"
#include "recon/orientation_map.h"
#include "recon/query_strands.h"
#include "recon/strands_2d.h"

namespace hair {
namespace {

// Stripes along angle `theta` (image axes, y down), period `period` pixels.
cv::Mat Stripes(double theta, double period, int size = 96) {
  cv::Mat image(size, size, CV_8UC3);
  const double nx = -std::sin(theta), ny = std::cos(theta);  // Across the stripes.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const auto v = cv::saturate_cast<std::uint8_t>(128 + 100 * std::cos(2 * std::numbers::pi * (x * nx + y * ny) / period));
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  return image;
}

TEST(OrientationMap, FindsTheStripesAngleAndIsUnsureOnAFlatImage) {
  for (double degrees : {0.0, 30.0, 90.0, 135.0}) {
    const double theta = degrees * std::numbers::pi / 180;
    const OrientationMap map = ComputeOrientationMap(Stripes(theta, 3.0), OrientationOptions());
    const double found = map.theta.at<float>(48, 48);
    EXPECT_LT(OrientationDifference(found, theta) * 180 / std::numbers::pi, 6.0) << degrees;
    EXPECT_GT(map.confidence.at<float>(48, 48), 0.3f) << degrees;
  }
  const OrientationMap flat = ComputeOrientationMap(cv::Mat(64, 64, CV_8UC3, cv::Scalar(90, 90, 90)), OrientationOptions());
  EXPECT_LT(flat.confidence.at<float>(32, 32), 0.05f);
  EXPECT_NEAR(OrientationDifference(0.1, std::numbers::pi - 0.1), 0.2, 1e-12);
}

TEST(Strands2d, TraceAlongTheOrientationAndStayInTheHair) {
  const double theta = 60 * std::numbers::pi / 180;
  const OrientationMap map = ComputeOrientationMap(Stripes(theta, 3.0, 128), OrientationOptions());
  cv::Mat hair = cv::Mat::zeros(128, 128, CV_32F);
  cv::circle(hair, {64, 64}, 50, cv::Scalar(1.0), cv::FILLED);
  const std::vector<Strand2d> strands = TraceStrands2d(map, hair, Strand2dOptions());
  ASSERT_GT(strands.size(), 5u);
  for (const Strand2d& s : strands) {
    const cv::Point2f d = s.back() - s.front();
    EXPECT_LT(OrientationDifference(std::atan2(d.y, d.x), theta) * 180 / std::numbers::pi, 8.0);
    for (const cv::Point2f& p : s) EXPECT_LE(std::hypot(p.x - 64, p.y - 64), 51.5);
  }
}

// A camera at z = -1 looking along +z at the origin's plane z = 0: pixel (u, v) sees
// ((u - 50) / 100, (v - 50) / 100, 0) at depth 1.
CameraRig PlaneCamera() {
  CameraRig rig;
  rig.intrinsics = {100, 100, 100, 100, 50, 50};
  CameraFrame f;
  f.world_to_camera = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1};
  rig.frames.push_back(f);
  return rig;
}

TEST(QueryStrands, LiftOntoTheDepthAndSplitAtPeaks) {
  const CameraRig rig = PlaneCamera();
  cv::Mat depth(100, 100, CV_32F, cv::Scalar(1.0f));
  Strand2d line;
  for (int u = 10; u <= 90; ++u) line.push_back(cv::Point2f(float(u), 50));
  QueryStrandOptions options;
  options.depth_median = 1;
  options.peak_distance = 0.02;  // One pixel is 1 cm here.
  auto lifted = LiftStrands({line}, depth, rig, 0, options);
  ASSERT_EQ(lifted.size(), 1u);
  for (const auto& p : lifted[0]) {
    EXPECT_NEAR(p[2], 0.0, 1e-9);
    EXPECT_NEAR(p[1], 0.0, 1e-9);
  }
  EXPECT_NEAR(lifted[0].front()[0], -0.4, 1e-6);
  // A step of 5 cm in depth half way is a peak: two pieces.
  depth.colRange(50, 100).setTo(1.05f);
  lifted = LiftStrands({line}, depth, rig, 0, options);
  EXPECT_EQ(lifted.size(), 2u);
}

TEST(QueryStrands, OrientAwayFromTheCrownAndMergeOverlapsOfOneDirectionOnly) {
  QueryStrandOptions options;
  std::vector<std::vector<std::array<double, 3>>> strands;
  std::vector<std::array<double, 3>> down;
  for (int i = 0; i <= 40; ++i) down.push_back({0.1, 1.75 - 0.005 * i, 0.0});  // A side strand falling.
  strands.push_back(std::vector(down.rbegin(), down.rend()));            // Given tip to root.
  EXPECT_EQ(OrientStrands(strands, options), 1u);
  EXPECT_GT(strands[0].front()[1], strands[0].back()[1]);
  // The same strand twice (1 mm apart) merges; reversed it does not.
  std::vector<std::array<double, 3>> near = down;
  for (auto& p : near) p[0] += 0.001;
  options.target_strands = 1;
  options.spacing = 0.005;
  EXPECT_EQ(MergeStrands({down, near}, options).num_strands(), 1u);
  options.target_strands = 100;
  EXPECT_EQ(MergeStrands({down, std::vector(near.rbegin(), near.rend())}, options).num_strands(), 2u);
  // A strand that overlaps another over most of its length and continues it is joined to it
  // (at 70% overlap; the absorb fraction is 60%).
  std::vector<std::array<double, 3>> longer;
  for (int i = 12; i <= 52; ++i) longer.push_back({0.1, 1.75 - 0.005 * i, 0.0});
  options.target_strands = 1;
  const HairModel merged = MergeStrands({down, longer}, options);
  ASSERT_EQ(merged.num_strands(), 1u);
  EXPECT_NEAR(merged.points[1], 1.75f, 1e-4f);
  EXPECT_NEAR(merged.points[merged.points.size() - 2], 1.75f - 0.26f, 0.006f);
  // Half overlapping, they stay two (the longer is kept when one must go).
  options.target_strands = 100;
  std::vector<std::array<double, 3>> half;
  for (int i = 20; i <= 60; ++i) half.push_back({0.1, 1.75 - 0.005 * i, 0.0});
  EXPECT_EQ(MergeStrands({down, half}, options).num_strands(), 2u);
}

TEST(HairSegmentation, SeparatesStripedHairFromSkinAroundAFace) {
  // A "head": striped dark hair over a skin-coloured disc, on a grey background.
  cv::Mat image(240, 240, CV_8UC3, cv::Scalar(160, 160, 160));
  cv::Mat truth = cv::Mat::zeros(240, 240, CV_8U);
  cv::circle(truth, {120, 110}, 80, cv::Scalar(255), cv::FILLED);
  cv::Mat face = cv::Mat::zeros(240, 240, CV_8U);
  cv::ellipse(face, {120, 140}, {50, 65}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  truth.setTo(0, face);
  const cv::Mat stripes = Stripes(std::numbers::pi / 2, 4.0, 240) * 0.35;
  stripes.copyTo(image, truth);
  image.setTo(cv::Scalar(120, 150, 200), face);
  HairCues cues;
  cues.person = (truth | face);
  cues.head_centre = cv::Point2f(120, 110);
  cues.head_radius = 80;
  // The video's skin colour (from another frame's face, in the pipeline).
  cv::Mat skin_pixel(1, 1, CV_8UC3, cv::Scalar(120, 150, 200)), skin_lab;
  cv::cvtColor(skin_pixel, skin_lab, cv::COLOR_BGR2Lab);
  SkinColour skin;
  for (int c = 0; c < 3; ++c) skin.median[std::size_t(c)] = skin_lab.at<cv::Vec3b>(0, 0)[c], skin.spread[std::size_t(c)] = 6;
  cues.skin = skin;
  const cv::Mat probability = SegmentHair(image, cues, HairSegmentationOptions());
  const MaskScore score = ScoreHairMask(probability, truth);
  EXPECT_GT(score.iou, 0.8);
  EXPECT_GT(score.accuracy, 0.9);
  // Without any cue, the texture seeds still find the striped region.
  const MaskScore texture = ScoreHairMask(SegmentHair(image, HairCues(), HairSegmentationOptions()), truth);
  EXPECT_GT(texture.iou, 0.45);  // Measured 0.53: the ring of hair around a face is harder than a photo of hair.
  HairSegmentationOptions bad;
  bad.work_width = 10;
  EXPECT_THROW(SegmentHair(image, cues, bad), std::exception);
}

TEST(HairAccuracy, OrientedPointsMatchThemselvesNotAShiftedOrReversedCopy) {
  HairModel a;
  for (int i = 0; i <= 50; ++i) a.points.insert(a.points.end(), {0.0f, 1.8f - 0.004f * float(i), 0.1f});
  a.strand_offsets.push_back(51);
  PrecisionRecall same = OrientedPointScore(a, a, 0.002, 20);
  EXPECT_DOUBLE_EQ(same.precision, 1.0);
  EXPECT_DOUBLE_EQ(same.recall, 1.0);
  HairModel shifted = a, reversed = a;
  for (std::size_t i = 0; i < shifted.num_points(); ++i) shifted.points[3 * i] += 0.01f;
  for (std::size_t i = 0; i < a.num_points(); ++i)
    for (int k = 0; k < 3; ++k) reversed.points[3 * i + std::size_t(k)] = a.points[3 * (a.num_points() - 1 - i) + std::size_t(k)];
  EXPECT_DOUBLE_EQ(OrientedPointScore(shifted, a, 0.004, 40).f1, 0.0);
  EXPECT_DOUBLE_EQ(OrientedPointScore(reversed, a, 0.004, 40).f1, 0.0);
}

// The real labelled photos (Figaro-1k, CelebAMask-HQ): a floor under the measured mean
// (benchmarks/RESULTS.md), so a change that breaks the segmentation on real hair fails here.
TEST(HairSegmentation, RealLabelledPhotos) {
  const std::filesystem::path data = std::filesystem::path(HAIR_SHARED_DATA_DIR) / "hair_masks";
  if (!std::filesystem::is_directory(data / "figaro1k" / "images")) GTEST_SKIP() << data << " is absent";
  double iou = 0;
  int photos = 0;
  for (const auto& e : std::filesystem::directory_iterator(data / "figaro1k" / "images")) {
    std::string stem = e.path().stem().string();
    stem = stem.substr(0, stem.rfind("-org"));
    const cv::Mat image = cv::imread(e.path().string(), cv::IMREAD_COLOR);
    const cv::Mat truth = cv::imread((data / "figaro1k" / "masks" / (stem + "-gt.pbm")).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty() || truth.empty()) << e.path();
    iou += ScoreHairMask(SegmentHairInPhoto(image, FaceOptions(), HairSegmentationOptions()), truth).iou;
    ++photos;
  }
  ASSERT_GT(photos, 0);
  std::printf("Figaro-1k: mean hair IoU %.3f over %d photos\n", iou / photos, photos);
  EXPECT_GT(iou / photos, 0.5);  // Measured 0.61.
}

}  // namespace
}  // namespace hair
