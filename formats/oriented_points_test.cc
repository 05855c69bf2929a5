#include "formats/oriented_points.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hair {
namespace {

TEST(OrientedPoints, ArcLengthSamplesOfAStraightStrandAreEvenlySpacedWithItsTangent) {
  HairModel model;
  const float strand[] = {0, 0, 0, 0, -0.03f, 0, 0, -0.1f, 0};  // 10 cm, uneven vertices.
  model.AddStrand(strand);
  const OrientedPoints points = SampleStrandsByArcLength(model, 0.01);
  ASSERT_EQ(points.size(), 11u);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(points.positions[3 * i + 1], -0.01f * float(i), 1e-6f) << i;
    EXPECT_FLOAT_EQ(points.tangents[3 * i + 1], -1.0f);
  }
}

TEST(OrientedPoints, ShortStrandsKeepRootAndTipAndPlaceholdersAreSkipped) {
  HairModel model;
  const float short_strand[] = {0, 0, 0, 0.001f, 0, 0};
  const float root_only[] = {5, 5, 5};
  model.AddStrand(short_strand);
  model.AddStrand(root_only);
  const OrientedPoints points = SampleStrandsByArcLength(model, 0.01);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_FLOAT_EQ(points.positions[3], 0.001f);
  EXPECT_FLOAT_EQ(points.tangents[0], 1.0f);
  EXPECT_EQ(StrandOrientedPoints(model).size(), 2u);
}

}  // namespace
}  // namespace hair
