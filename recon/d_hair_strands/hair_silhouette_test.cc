// The hair as the frames see it (hair_silhouette.h) on cases with a known answer.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "base/errors.h"
#include "recon/d_hair_strands/hair_silhouette.h"

namespace hair {
namespace {

// One camera at the origin looking along +z, 100 x 100 pixels, focal length 100, and a
// horizontal strand 1 m away along row 49, from x = -0.3 to 0.3 (pixels 19 to 79).
CameraRig OneCamera() {
  CameraRig rig;
  rig.intrinsics = {100, 100, 100, 100, 49, 49};
  rig.frames.resize(1);
  return rig;
}

HairModel HorizontalStrand() {
  HairModel strand;
  for (int i = 0; i <= 6; ++i) strand.points.insert(strand.points.end(), {-0.3f + 0.1f * float(i), 0.0f, 1.0f});
  strand.strand_offsets = {0, 7};
  return strand;
}

// Table 1's lines: drawn where the strand projects, and with a head's depth, hidden where the
// head is in front and drawn where the strand passes in front of it.
TEST(HairSilhouette, StrandLinesAreDrawnWhereTheyProjectAndHiddenOnlyBehindTheHead) {
  const CameraRig rig = OneCamera();
  const HairModel strand = HorizontalStrand();
  const cv::Mat lines = DrawStrandLines(strand, rig, 0);
  EXPECT_EQ(cv::countNonZero(lines), 61);
  EXPECT_EQ(lines.at<std::uint8_t>(49, 50), 255);
  EXPECT_EQ(lines.at<std::uint8_t>(49, 10), 0);
  EXPECT_EQ(cv::countNonZero(lines.row(40)), 0);
  // A head covering the left half of the frame at 0.9 m hides the left half of the strand; one at
  // 1.1 m hides nothing.
  cv::Mat near(100, 100, CV_32F, cv::Scalar(0)), far(100, 100, CV_32F, cv::Scalar(0));
  near.colRange(0, 50).setTo(0.9f);
  far.colRange(0, 50).setTo(1.1f);
  const cv::Mat hidden = DrawStrandLines(strand, rig, 0, near), in_front = DrawStrandLines(strand, rig, 0, far);
  EXPECT_EQ(cv::countNonZero(in_front), 61);
  EXPECT_EQ(cv::countNonZero(hidden.colRange(0, 50)), 0);
  EXPECT_EQ(cv::countNonZero(hidden.colRange(50, 100)), cv::countNonZero(lines.colRange(50, 100)));
  EXPECT_THROW(DrawStrandLines(strand, rig, 0, cv::Mat(10, 10, CV_32F, cv::Scalar(0))), ValueError);
}

// Agreement with masks: 1 against the strand's own line, the fraction it covers of a wider mask,
// and what a head in front takes away.
TEST(HairSilhouette, AgreementIsTheMeanIoUOfTheVisibleLinesAgainstTheMasks) {
  const CameraRig rig = OneCamera();
  const HairModel strand = HorizontalStrand();
  const cv::Mat own = DrawStrandLines(strand, rig, 0);
  EXPECT_DOUBLE_EQ(HairMaskAgreement(strand, rig, {own}, {}, {0}), 1.0);
  cv::Mat band(100, 100, CV_32F, cv::Scalar(0));
  band.rowRange(48, 51).colRange(19, 80).setTo(1.0f);  // Three rows: the line is a third of it.
  EXPECT_NEAR(HairMaskAgreement(strand, rig, {band}, {}, {0}), 1.0 / 3.0, 1e-9);
  cv::Mat head(100, 100, CV_32F, cv::Scalar(0));
  head.colRange(0, 50).setTo(0.5f);
  EXPECT_NEAR(HairMaskAgreement(strand, rig, {own}, {head}, {0}), 30.0 / 61.0, 1e-9);
  EXPECT_THROW(HairMaskAgreement(strand, rig, {}, {}, {0}), ValueError);
}

}  // namespace
}  // namespace hair
