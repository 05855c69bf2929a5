// Unit tests of part B (images to 2D strands): orientation maps, 2D tracing, hair segmentation;
// and the segmentation on the real labelled photos of ../shared/data/hair_masks when they are there.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "benchmarks/measures/hair_accuracy.h"
#include "formats/cameras.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/b_strands_2d/hair_segmentation.h"
#include "recon/b_strands_2d/orientation_map.h"
#include "recon/b_strands_2d/strands_2d.h"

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
