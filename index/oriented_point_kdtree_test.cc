#include "index/oriented_point_kdtree.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formats/example_model.h"

namespace hair {
namespace {

float SquaredDistance(const float* a, const float* b) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

// Brute force, with the tree's conventions: ties go to the smaller index; `compatible` filters by
// the tangent; points at or beyond `max_distance` do not count.
OrientedPointKdTree::Neighbour BruteForce(const OrientedPoints& points, const float* p, const float* t, float max_distance) {
  OrientedPointKdTree::Neighbour best;
  float best_distance = max_distance * max_distance;
  for (std::size_t j = 0; j < points.size(); ++j) {
    const float* u = &points.tangents[3 * j];
    if (t && u[0] * t[0] + u[1] * t[1] + u[2] * t[2] <= 0) continue;
    const float d = SquaredDistance(p, &points.positions[3 * j]);
    if (d < best_distance) {
      best_distance = d;
      best = {static_cast<std::uint32_t>(j), d};
    }
  }
  return best;
}

TEST(OrientedPointKdTree, NearestAndNearestCompatibleEqualBruteForceOnRandomSets) {
  for (std::uint64_t seed : {1, 2, 3}) {
    for (std::size_t n : {1, 7, 100, 5000}) {
      const OrientedPoints points = RandomOrientedPoints(n, seed, 0.1f);
      const OrientedPointKdTree tree(points, seed == 3 ? 1 : 12);
      const OrientedPoints queries = RandomOrientedPoints(400, seed + 100, 0.15f);  // Some outside the points' box.
      for (std::size_t i = 0; i < queries.size(); ++i) {
        const float* p = &queries.positions[3 * i];
        const float* t = &queries.tangents[3 * i];
        const auto nearest = tree.Nearest(p);
        const auto expected = BruteForce(points, p, nullptr, 1e18f);
        ASSERT_EQ(nearest.index, expected.index) << "n " << n << " query " << i;
        ASSERT_FLOAT_EQ(nearest.squared_distance, expected.squared_distance);
        for (float bound : {1e30f, 0.02f}) {
          const auto compatible = tree.NearestCompatible(p, t, bound);
          const auto expected_compatible = BruteForce(points, p, t, bound);
          ASSERT_EQ(compatible.index, expected_compatible.index) << "n " << n << " query " << i << " bound " << bound;
          if (compatible.index != OrientedPointKdTree::Neighbour::kNone) {
            ASSERT_FLOAT_EQ(compatible.squared_distance, expected_compatible.squared_distance);
          }
        }
      }
    }
  }
}

TEST(OrientedPointKdTree, TiesGoToTheSmallerIndexAndOppositeTangentsAreSkipped) {
  OrientedPoints points;
  // Three points at the same place; the first points down, the other two up.
  points.positions = {0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0};
  points.tangents = {0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
  const OrientedPointKdTree tree(points, 1);
  const float origin[3] = {0, 0, 0}, up[3] = {0, 1, 0}, down[3] = {0, -1, 0}, sideways[3] = {1, 0, 0};
  EXPECT_EQ(tree.Nearest(origin).index, 0u);
  EXPECT_EQ(tree.NearestCompatible(origin, up).index, 1u);
  EXPECT_EQ(tree.NearestCompatible(origin, down).index, 0u);
  // Perpendicular tangents (dot product 0) are not compatible.
  EXPECT_EQ(tree.NearestCompatible(origin, sideways).index, OrientedPointKdTree::Neighbour::kNone);
  EXPECT_EQ(tree.NearestCompatible(origin, up, 0.5f).index, 1u);
  const float far[3] = {5, 0, 0};
  EXPECT_EQ(tree.NearestCompatible(far, down, 1.0f).index, OrientedPointKdTree::Neighbour::kNone);  // Beyond the bound.
}

TEST(OrientedPointKdTree, EmptyTreeFindsNothing) {
  const OrientedPointKdTree tree(OrientedPoints{});
  const float p[3] = {0, 0, 0};
  EXPECT_EQ(tree.Nearest(p).index, OrientedPointKdTree::Neighbour::kNone);
  EXPECT_EQ(tree.NearestCompatible(p, p).index, OrientedPointKdTree::Neighbour::kNone);
  EXPECT_TRUE(tree.Serialize().empty());
}

TEST(OrientedPointKdTree, SerialisedTreeLoadsAndAnswersAsTheBuiltOne) {
  const OrientedPoints points = RandomOrientedPoints(3000, 9, 0.1f);
  const OrientedPointKdTree built(points);
  const std::vector<std::uint8_t> bytes = built.Serialize();
  ASSERT_GT(bytes.size(), 3000u * 12u);  // FLANN keeps its own reordered copy of the positions.
  const OrientedPointKdTree loaded(points, bytes, "test");
  const OrientedPoints queries = RandomOrientedPoints(300, 10, 0.12f);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const float* p = &queries.positions[3 * i];
    const float* t = &queries.tangents[3 * i];
    ASSERT_EQ(loaded.Nearest(p).index, built.Nearest(p).index);
    ASSERT_EQ(loaded.NearestCompatible(p, t).index, built.NearestCompatible(p, t).index);
  }
  OrientedPoints fewer = points;
  fewer.positions.resize(300);
  fewer.tangents.resize(300);
  EXPECT_ANY_THROW(OrientedPointKdTree(fewer, bytes, "test"));
}

}  // namespace
}  // namespace hair
