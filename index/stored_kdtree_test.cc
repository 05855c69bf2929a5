#include "index/stored_kdtree.h"

#include <gtest/gtest.h>

#include "formats/example_model.h"

namespace hair {
namespace {

OrientedPoints InTreeOrder(const OrientedPoints& points) {
  const auto order = OrderForStoredKdTree(points);
  OrientedPoints ordered;
  ordered.positions = PermuteRows(points.positions, order, 3);
  ordered.tangents = PermuteRows(points.tangents, order, 3);
  return ordered;
}

// FLANN's tree over the same (ordered) points is the reference: same indices, same distances.
TEST(StoredKdTree, AnswersAsFlannsTreeOnRandomSetsWithBoundsAndQueriesOutside) {
  for (std::uint64_t seed : {1, 2, 3}) {
    for (std::size_t n : {0, 1, 8, 9, 100, 5000}) {
      const OrientedPoints points = InTreeOrder(RandomOrientedPoints(n, seed, 0.1f));
      const StoredKdTree stored(points);
      ASSERT_EQ(stored.CheckOrder(), "") << "n " << n;
      const OrientedPointKdTree reference(points);
      const OrientedPoints queries = RandomOrientedPoints(400, seed + 100, 0.15f);
      for (std::size_t i = 0; i < queries.size(); ++i) {
        const float* p = &queries.positions[3 * i];
        const float* t = &queries.tangents[3 * i];
        const auto a = stored.Nearest(p), b = reference.Nearest(p);
        ASSERT_EQ(a.index, b.index) << "n " << n << " query " << i;
        ASSERT_EQ(a.squared_distance, b.squared_distance);
        for (float bound : {1e30f, 0.02f}) {
          const auto c = stored.NearestCompatible(p, t, bound), d = reference.NearestCompatible(p, t, bound);
          ASSERT_EQ(c.index, d.index) << "n " << n << " query " << i << " bound " << bound;
          if (c.index != StoredKdTree::Neighbour::kNone) {
            ASSERT_EQ(c.squared_distance, d.squared_distance);
          }
        }
      }
    }
  }
}

TEST(StoredKdTree, TiesGoToTheSmallerIndexOnAGridOfEqualCoordinates) {
  // Many equal coordinates (a lattice, every point twice with opposite tangents).
  OrientedPoints points;
  for (int x = 0; x < 6; ++x) {
    for (int y = 0; y < 6; ++y) {
      for (int s : {1, -1}) {
        points.positions.insert(points.positions.end(), {float(x), float(y), 0.0f});
        points.tangents.insert(points.tangents.end(), {0.0f, float(s), 0.0f});
      }
    }
  }
  const OrientedPoints ordered = InTreeOrder(points);
  const StoredKdTree stored(ordered);
  ASSERT_EQ(stored.CheckOrder(), "");
  const OrientedPointKdTree reference(ordered);
  const float up[3] = {0, 1, 0}, down[3] = {0, -1, 0};
  for (float qx = -0.5f; qx <= 6; qx += 0.5f) {
    for (float qy = -0.5f; qy <= 6; qy += 0.5f) {
      const float q[3] = {qx, qy, 0.0f};
      ASSERT_EQ(stored.Nearest(q).index, reference.Nearest(q).index) << qx << " " << qy;
      ASSERT_EQ(stored.NearestCompatible(q, up).index, reference.NearestCompatible(q, up).index);
      ASSERT_EQ(stored.NearestCompatible(q, down).index, reference.NearestCompatible(q, down).index);
    }
  }
}

TEST(StoredKdTree, CheckOrderFindsPointsOutOfOrder) {
  OrientedPoints points = InTreeOrder(RandomOrientedPoints(200, 4, 0.1f));
  ASSERT_EQ(StoredKdTree(points).CheckOrder(), "");
  // The root splits at point 100: swap the first point with the last (opposite halves).
  for (int k = 0; k < 3; ++k) std::swap(points.positions[std::size_t(k)], points.positions[3 * 199 + std::size_t(k)]);
  EXPECT_NE(StoredKdTree(points).CheckOrder(), "");
  EXPECT_NE(StoredKdTree(RandomOrientedPoints(200, 5, 0.1f)).CheckOrder(), "");  // Not ordered at all.
}

TEST(StoredKdTree, RefusesMismatchedTangents) {
  OrientedPoints points = RandomOrientedPoints(10, 6, 0.1f);
  points.tangents.pop_back();
  EXPECT_ANY_THROW(StoredKdTree{points});
  EXPECT_ANY_THROW(OrderForStoredKdTree(points));
}

}  // namespace
}  // namespace hair
