// Unit tests of part D's 3D query strands: lifting onto the depth, splitting, orienting, merging.
#include <gtest/gtest.h>

#include <cmath>

#include "formats/cameras.h"
#include "recon/d_hair_strands/query_strands.h"

namespace hair {
namespace {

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

}  // namespace
}  // namespace hair
