// Unit tests of the accuracy measures that score runs against the rendered truth.
#include <gtest/gtest.h>

#include "benchmarks/measures/hair_accuracy.h"
#include "formats/hair_model.h"

namespace hair {
namespace {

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

}  // namespace
}  // namespace hair
