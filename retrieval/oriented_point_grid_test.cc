#include "retrieval/oriented_point_grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formats/example_model.h"

namespace hair {
namespace {

float BruteForce(const OrientedPoints& target, const float* p, const float* t, float max_distance) {
  float best = max_distance;
  for (std::size_t j = 0; j < target.size(); ++j) {
    const float* u = &target.tangents[3 * j];
    if (u[0] * t[0] + u[1] * t[1] + u[2] * t[2] <= 0) continue;
    const float* q = &target.positions[3 * j];
    best = std::min(best, std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2])));
  }
  return best;
}

TEST(OrientedPointGrid, NearestCompatibleMatchesBruteForce) {
  for (float cell : {0.005f, 0.02f, 0.3f}) {
    const OrientedPoints target = RandomOrientedPoints(3000, 1, 0.1f);
    const OrientedPointGrid grid(target, cell);
    const OrientedPoints queries = RandomOrientedPoints(500, 2, 0.15f);  // Some outside the grid's box.
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const float* p = &queries.positions[3 * i];
      const float* t = &queries.tangents[3 * i];
      ASSERT_FLOAT_EQ(grid.NearestCompatible(p, t, 0.5f), BruteForce(target, p, t, 0.5f)) << "cell " << cell << " query " << i;
      ASSERT_FLOAT_EQ(grid.NearestCompatible(p, t, 0.01f), BruteForce(target, p, t, 0.01f)) << "cell " << cell << " query " << i;
    }
  }
}

TEST(OrientedPointGrid, OppositeTangentsAreNotNeighbours) {
  OrientedPoints target;
  target.positions = {0, 0, 0, 1, 0, 0};
  target.tangents = {0, -1, 0, 0, 1, 0};
  const OrientedPointGrid grid(target, 0.1f);
  const float p[3] = {0, 0, 0}, up[3] = {0, 1, 0};
  EXPECT_FLOAT_EQ(grid.NearestCompatible(p, up, 10.0f), 1.0f);  // The point at the origin points down.
}

TEST(OrientedPointGrid, AModelIsAtDistanceZeroFromItself) {
  ExampleModelOptions options;
  options.num_strands = 200;
  const HairModel model = MakeExampleHairModel(options);
  const OrientedPoints points = StrandOrientedPoints(model);
  EXPECT_EQ(points.size(), model.num_points());
  const OrientedPointGrid grid(points, 0.01f);
  EXPECT_DOUBLE_EQ(MeanCompatibleDistance(points, grid, 1.0f), 0.0);
}

}  // namespace
}  // namespace hair
