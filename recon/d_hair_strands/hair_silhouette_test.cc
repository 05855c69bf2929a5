// The hair as the frames see it (hair_silhouette.h) on cases with a known answer.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <numbers>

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

// A strand that leaves the frame is drawn where it is inside, one outside is not drawn; along a
// long segment (81 pixels) the depth runs from end to end, so a head between its ends' depths
// hides the far part and only that, in the lines and in the orientation alike.
TEST(HairSilhouette, StrandsAreClippedToTheFrameAndTheirDepthRunsAlongLongSegments) {
  const CameraRig rig = OneCamera();
  HairModel wide;
  wide.points = {-1.0f, 0.0f, 1.0f, 1.0f, 0.0f, 1.0f, 2.0f, 0.0f, 1.0f, 3.0f, 0.0f, 1.0f};
  wide.strand_offsets = {0, 2, 4};  // Pixels -51 to 149 on row 49, then 249 to 349.
  const cv::Mat lines = DrawStrandLines(wide, rig, 0);
  EXPECT_EQ(cv::countNonZero(lines), 100);
  EXPECT_EQ(cv::countNonZero(lines.row(49)), 100);
  EXPECT_EQ(cv::countNonZero(DrawStrandOrientation(wide, rig, 0) == 0.0f), 100);

  // From 1.2 m at pixel 9 to 0.8 m at pixel 89; a head at 1.0125 m hides the 38 nearest pixel 9.
  HairModel slanted;
  slanted.points = {-0.48f, 0.0f, 1.2f, 0.32f, 0.0f, 0.8f};
  slanted.strand_offsets = {0, 2};
  const cv::Mat head(100, 100, CV_32F, cv::Scalar(1.0125f));
  const cv::Mat seen = DrawStrandLines(slanted, rig, 0, head);
  EXPECT_EQ(cv::countNonZero(DrawStrandLines(slanted, rig, 0)), 81);
  EXPECT_EQ(cv::countNonZero(seen), 43);
  EXPECT_EQ(cv::countNonZero(seen.colRange(0, 47)), 0);
  EXPECT_EQ(seen.at<std::uint8_t>(49, 89), 255);
  const cv::Mat theta = DrawStrandOrientation(slanted, rig, 0, head);
  EXPECT_EQ(cv::countNonZero(theta == theta), 43);  // NaN is not equal to itself.
  EXPECT_TRUE(std::isnan(theta.at<float>(49, 46)));
  EXPECT_FLOAT_EQ(theta.at<float>(49, 89), 0.0f);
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

// The strands' direction as a camera sees it: the horizontal strand's 0 along its line, NaN off
// it; where a vertical strand crosses it, the nearer one's direction; behind the head, nothing.
TEST(HairSilhouette, TheDrawnOrientationIsTheNearestStrandsDirection) {
  const CameraRig rig = OneCamera();
  HairModel strands = HorizontalStrand();
  const cv::Mat alone = DrawStrandOrientation(strands, rig, 0);
  ASSERT_EQ(alone.type(), CV_32F);
  EXPECT_EQ(cv::countNonZero(alone == alone), 61);  // NaN is not equal to itself.
  EXPECT_FLOAT_EQ(alone.at<float>(49, 30), 0.0f);
  EXPECT_TRUE(std::isnan(alone.at<float>(40, 30)));
  // A vertical strand through x = 0 (column 49), from y = -0.2 to 0.2 at depth `z`.
  auto with_vertical = [&](float z) {
    HairModel both = strands;
    for (int i = 0; i <= 4; ++i) both.points.insert(both.points.end(), {0.0f, (-0.2f + 0.1f * float(i)) * z, z});
    both.strand_offsets.push_back(std::uint32_t(both.num_points()));
    return DrawStrandOrientation(both, rig, 0);
  };
  const float half_pi = float(std::numbers::pi / 2);
  EXPECT_NEAR(with_vertical(0.8f).at<float>(49, 49), half_pi, 1e-6);  // In front: its direction.
  EXPECT_NEAR(with_vertical(0.8f).at<float>(40, 49), half_pi, 1e-6);
  EXPECT_FLOAT_EQ(with_vertical(1.2f).at<float>(49, 49), 0.0f);       // Behind: the horizontal one's.
  cv::Mat head(100, 100, CV_32F, cv::Scalar(0));
  head.colRange(0, 50).setTo(0.9f);
  const cv::Mat hidden = DrawStrandOrientation(strands, rig, 0, head);
  EXPECT_TRUE(std::isnan(hidden.at<float>(49, 30)));
  EXPECT_FLOAT_EQ(hidden.at<float>(49, 60), 0.0f);
  EXPECT_THROW(DrawStrandOrientation(strands, rig, 0, cv::Mat(10, 10, CV_32F, cv::Scalar(0))), ValueError);
}

// Agreement with an orientation map: 1 where the map runs along the strand, -1 across it, 0 at
// 45 degrees; only the confident pixels of the mask count, and a frame without any scores 0.
TEST(HairSilhouette, OrientationAgreementIsTheMeanCosineOfTwiceTheAngle) {
  const CameraRig rig = OneCamera();
  const HairModel strand = HorizontalStrand();
  cv::Mat hair(100, 100, CV_8U, cv::Scalar(255));
  auto map_at = [](double theta, float confidence) {
    return OrientationMap{cv::Mat(100, 100, CV_32F, cv::Scalar(theta)), cv::Mat(100, 100, CV_32F, cv::Scalar(confidence))};
  };
  auto agreement = [&](const OrientationMap& map, const cv::Mat& mask) { return HairOrientationAgreements(strand, rig, {map}, {mask}, {}, {0}, 0.3).at(0); };
  EXPECT_NEAR(agreement(map_at(0, 1), hair), 1.0, 1e-6);
  EXPECT_NEAR(agreement(map_at(std::numbers::pi - 0.01, 1), hair), std::cos(0.02), 1e-5);  // Undirected: pi is 0.
  EXPECT_NEAR(agreement(map_at(std::numbers::pi / 2, 1), hair), -1.0, 1e-6);
  EXPECT_NEAR(agreement(map_at(std::numbers::pi / 4, 1), hair), 0.0, 1e-6);
  EXPECT_EQ(agreement(map_at(0, 0.2f), hair), 0.0);  // Not confident: no pixel counts.
  // The map crosswise on the right half and along on the left, the mask on the left only: 1.
  OrientationMap half = map_at(0, 1);
  half.theta.colRange(50, 100).setTo(std::numbers::pi / 2);
  cv::Mat left(100, 100, CV_8U, cv::Scalar(0));
  left.colRange(0, 50).setTo(255);
  EXPECT_NEAR(agreement(half, left), 1.0, 1e-6);
  EXPECT_NEAR(agreement(half, hair), (31.0 - 30.0) / 61.0, 1e-6);  // Columns 19..49 along, 50..79 across.
  EXPECT_THROW(HairOrientationAgreements(strand, rig, {}, {hair}, {}, {0}, 0.3), ValueError);
  EXPECT_THROW(HairOrientationAgreements(strand, rig, {map_at(0, 1)}, {cv::Mat(10, 10, CV_8U, cv::Scalar(0))}, {}, {0}, 0.3), ValueError);
}

// Trimming to the masks: the strand (x = -0.3 to 0.3, pixels 19 to 79, root on the left) against
// hair on the columns left of 50 is cut after its vertex at x = 0 (pixel 49) and resampled there;
// a third of the frames that see a vertex decides; what the head hides, and a strand that
// leaves the hair and comes back, stay; a strand rooted off the hair goes.
TEST(HairSilhouette, TrimmingCutsTheTipsAThirdOfTheFramesSeeOffTheirMasks) {
  CameraRig rig = OneCamera();
  rig.frames.resize(3);
  HairModel strand = HorizontalStrand();
  for (int i = 0; i <= 6; ++i) strand.colors.insert(strand.colors.end(), {float(i) / 6, 0.5f, 0.25f});
  cv::Mat left(100, 100, CV_8U, cv::Scalar(0)), all(100, 100, CV_8U, cv::Scalar(255));
  left.colRange(0, 50).setTo(255);
  StrandTrimOptions options;
  StrandTrimReport report;
  const HairModel cut = TrimStrandsToMasks(strand, rig, {left, left, all}, {}, {0, 1, 2}, options, &report);
  ASSERT_EQ(cut.num_strands(), 1u);
  ASSERT_EQ(cut.num_points(), 7u);
  EXPECT_NEAR(cut.points[0], -0.3f, 1e-6);
  EXPECT_NEAR(cut.points[3 * 6], 0.0f, 1e-6);
  EXPECT_NEAR(cut.points[3 * 3], -0.15f, 1e-6);
  EXPECT_NEAR(cut.colors[3 * 6], 0.5f, 1e-6);  // The colour of the vertex at x = 0, the fourth.
  EXPECT_EQ(report.trimmed, 1u);
  EXPECT_EQ(report.removed, 0u);
  EXPECT_NEAR(report.mean_length_before, 0.6, 1e-6);
  EXPECT_NEAR(report.mean_length_after, 0.3, 1e-6);
  // One frame of three off the hair is under the default third: the strand stays as it was.
  const HairModel kept = TrimStrandsToMasks(strand, rig, {left, all, all}, {}, {0, 1, 2}, options);
  EXPECT_EQ(kept.points, strand.points);
  EXPECT_EQ(kept.colors, strand.colors);
  // Two of five are a third but not a majority: cut by default, kept with off_fraction 0.5.
  {
    CameraRig five = OneCamera();
    five.frames.resize(5);
    const std::vector<cv::Mat> two_of_five = {left, left, all, all, all};
    EXPECT_NEAR(TrimStrandsToMasks(strand, five, two_of_five, {}, {0, 1, 2, 3, 4}, options).points[3 * 6], 0.0f, 1e-6);
    StrandTrimOptions majority = options;
    majority.off_fraction = 0.5;
    EXPECT_EQ(TrimStrandsToMasks(strand, five, two_of_five, {}, {0, 1, 2, 3, 4}, majority).points, strand.points);
  }
  // A head in front of the right half hides the tip from every frame: nothing is cut.
  cv::Mat head(100, 100, CV_32F, cv::Scalar(0));
  head.colRange(50, 100).setTo(0.5f);
  EXPECT_EQ(TrimStrandsToMasks(strand, rig, {left, left, left}, {head, head, head}, {0, 1, 2}, options).points, strand.points);
  // Off the hair in the middle only (a gap in the mask): the tip is hair again, the strand stays.
  cv::Mat gap = all.clone();
  gap.colRange(35, 45).setTo(0);
  EXPECT_EQ(TrimStrandsToMasks(strand, rig, {gap, gap, gap}, {}, {0, 1, 2}, options).points, strand.points);
  // Rooted off the hair: removed.
  const cv::Mat none(100, 100, CV_8U, cv::Scalar(0));
  StrandTrimReport gone;
  EXPECT_EQ(TrimStrandsToMasks(strand, rig, {none, none, none}, {}, {0, 1, 2}, options, &gone).num_strands(), 0u);
  EXPECT_EQ(gone.removed, 1u);
  // Hair up to column 48: the tolerance keeps the vertex at pixel 49; without it, the cut comes a vertex earlier.
  cv::Mat short_of(100, 100, CV_8U, cv::Scalar(0));
  short_of.colRange(0, 49).setTo(255);
  EXPECT_NEAR(TrimStrandsToMasks(strand, rig, {short_of, short_of, short_of}, {}, {0, 1, 2}, options).points[3 * 6], 0.0f, 1e-6);
  options.tolerance_pixels = 0;
  EXPECT_NEAR(TrimStrandsToMasks(strand, rig, {short_of, short_of, short_of}, {}, {0, 1, 2}, options).points[3 * 6], -0.1f, 1e-6);
  EXPECT_THROW(TrimStrandsToMasks(strand, rig, {left}, {}, {0}, options), ValueError);
  EXPECT_THROW(TrimStrandsToMasks(strand, rig, {left, left, cv::Mat(10, 10, CV_8U)}, {}, {0, 1, 2}, options), ValueError);
  options.off_fraction = 0;
  EXPECT_THROW(options.Check(), ValueError);
}

// The bare head (part D's trim): the strand over a head behind it (1.1 m) on the right half, the
// hair probability on the left half: the person mask loses the right half, so the tip is cut
// there as against hair on the left; what a hat covers and the body below the head stay.
TEST(HairSilhouette, HairOverAHeadTheMasksSeeBareIsCut) {
  CameraRig rig = OneCamera();
  rig.frames.resize(3);
  const HairModel strand = HorizontalStrand();
  const cv::Mat person(100, 100, CV_8U, cv::Scalar(255));
  cv::Mat head(100, 100, CV_32F, cv::Scalar(0)), hair(100, 100, CV_32F, cv::Scalar(0.1f)), covered(100, 100, CV_8U, cv::Scalar(0));
  head.colRange(50, 100).setTo(1.1f);
  hair.colRange(0, 50).setTo(0.9f);
  const cv::Mat bare = PersonLessBareHead(person, head, hair, {});
  EXPECT_EQ(cv::countNonZero(bare), 50 * 100);
  EXPECT_EQ(cv::countNonZero(bare.colRange(0, 50)), 50 * 100);
  const StrandTrimOptions options;
  const HairModel cut = TrimStrandsToMasks(strand, rig, {bare, bare, bare}, {head, head, head}, {0, 1, 2}, options);
  ASSERT_EQ(cut.num_strands(), 1u);
  EXPECT_NEAR(cut.points[3 * 6], 0.0f, 1e-6);
  // Covered by a hat: hair, nothing is cut.
  covered.colRange(50, 100).setTo(255);
  const cv::Mat under_hat = PersonLessBareHead(person, head, hair, covered);
  EXPECT_EQ(cv::countNonZero(under_hat), 100 * 100);
  EXPECT_EQ(TrimStrandsToMasks(strand, rig, {under_hat, under_hat, under_hat}, {head, head, head}, {0, 1, 2}, options).points, strand.points);
  // No head behind the right half (the body, the background): the person mask alone decides.
  const cv::Mat no_head(100, 100, CV_32F, cv::Scalar(0));
  EXPECT_EQ(cv::countNonZero(PersonLessBareHead(person, no_head, hair, {})), 100 * 100);
  // An 8-bit hair mask reads as the probability does; sizes must agree.
  EXPECT_EQ(cv::countNonZero(PersonLessBareHead(person, head, cv::Mat(hair > 0.5f), {}) != bare), 0);
  EXPECT_THROW(PersonLessBareHead(person, head, cv::Mat(10, 10, CV_32F, cv::Scalar(0)), {}), ValueError);
  EXPECT_THROW(PersonLessBareHead(cv::Mat(100, 100, CV_32F, cv::Scalar(1)), head, hair, {}), ValueError);
}

}  // namespace
}  // namespace hair
