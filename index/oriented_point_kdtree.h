// A k-d tree over a style's strand samples (FLANN's single k-d tree, searched exactly), with the
// query the strand distance needs (the paper's Eq. 1): the nearest sample whose tangent has a
// positive dot product with the query's. The search filters during the tree descent, so it goes
// on until a compatible sample is found and no closer one can exist, in one traversal.
//
// Retrieval does not build these: the index stores each style's samples in the order of a k-d
// tree (indexer/stored_kdtree.h), searched as read. This FLANN tree is the reference that
// `hairindex verify` and the tests check the stored one against, and serves point sets that are
// not in the index (query makers, benchmarks). FLANN's serialised form was measured and not
// stored (benchmarks/RESULTS.md, "k-d trees"): 17 bytes a sample against the samples' 9, and
// FLANN does not validate it.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "formats/oriented_points.h"

namespace hair {

class OrientedPointKdTree {
 public:
  struct Neighbour {
    std::uint32_t index = kNone;    // Into the points; kNone when there is none.
    float squared_distance = 0;     // Square metres.
    static constexpr std::uint32_t kNone = 0xffffffffu;
  };

  /// Builds the tree over a copy of `points` (at most 2^32 - 2). @param leaf_size  points per leaf.
  explicit OrientedPointKdTree(OrientedPoints points, int leaf_size = 12);
  /// Loads a tree saved by `Serialize` over the same points, for the benchmark that compares loading
  /// with rebuilding. Trusted bytes only: FLANN does not validate them, and the index never stores
  /// them.
  OrientedPointKdTree(OrientedPoints points, std::span<const std::uint8_t> serialised, const std::string& name);
  ~OrientedPointKdTree();
  OrientedPointKdTree(OrientedPointKdTree&&) noexcept;
  OrientedPointKdTree& operator=(OrientedPointKdTree&&) noexcept;

  /// FLANN's serialised form of the tree (and its reordered copy of the positions).
  std::vector<std::uint8_t> Serialize() const;

  /// The nearest point (ties: the smaller index). kNone on an empty tree.
  Neighbour Nearest(const float position[3]) const;
  /// The nearest point whose tangent u has tangent . u > 0; kNone when no point qualifies or none
  /// is closer than `max_distance` (metres).
  Neighbour NearestCompatible(const float position[3], const float tangent[3], float max_distance = 1e30f) const;

  const OrientedPoints& points() const;
  std::size_t size() const { return points().size(); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair
