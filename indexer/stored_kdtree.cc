#include "indexer/stored_kdtree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "formats/errors.h"

namespace hair {
namespace {

struct Box {
  float lo[3], hi[3];
};

Box PointsBox(const std::vector<float>& positions) {
  Box box{{0, 0, 0}, {0, 0, 0}};
  if (positions.empty()) return box;
  for (int k = 0; k < 3; ++k) box.lo[k] = box.hi[k] = positions[std::size_t(k)];
  for (std::size_t i = 0; i < positions.size(); i += 3) {
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = std::min(box.lo[k], positions[i + std::size_t(k)]);
      box.hi[k] = std::max(box.hi[k], positions[i + std::size_t(k)]);
    }
  }
  return box;
}

int LongestAxis(const Box& box) {
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (box.hi[k] - box.lo[k] > box.hi[axis] - box.lo[axis]) axis = k;
  }
  return axis;
}

float SquaredDistanceToBox(const float* p, const Box& box) {
  float d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const float d = p[k] < box.lo[k] ? box.lo[k] - p[k] : (p[k] > box.hi[k] ? p[k] - box.hi[k] : 0.0f);
    d2 += d * d;
  }
  return d2;
}

void Order(const std::vector<float>& positions, std::uint32_t* begin, std::uint32_t* end, Box box) {
  while (std::size_t(end - begin) > kStoredKdTreeLeafSize) {
    const int axis = LongestAxis(box);
    std::uint32_t* middle = begin + (end - begin) / 2;
    std::nth_element(begin, middle, end, [&](std::uint32_t a, std::uint32_t b) {
      const float pa = positions[3 * std::size_t(a) + std::size_t(axis)], pb = positions[3 * std::size_t(b) + std::size_t(axis)];
      return pa < pb || (pa == pb && a < b);
    });
    const float split = positions[3 * std::size_t(*middle) + std::size_t(axis)];
    Box left = box, right = box;
    left.hi[axis] = split;
    right.lo[axis] = split;
    Order(positions, begin, middle, left);
    begin = middle + 1;
    box = right;
  }
}

// The search, for one query; `accept` filters candidate points by index.
template <typename Accept>
struct Search {
  const float* positions;
  const float* query;
  Accept accept;
  float best = std::numeric_limits<float>::max();
  std::uint32_t best_index = OrientedPointKdTree::Neighbour::kNone;

  void Consider(std::uint32_t i) {
    const float* p = positions + 3 * std::size_t(i);
    const float dx = p[0] - query[0], dy = p[1] - query[1], dz = p[2] - query[2];
    const float d2 = dx * dx + dy * dy + dz * dz;
    if ((d2 < best || (d2 == best && i < best_index)) && accept(i)) {
      best = d2;
      best_index = i;
    }
  }

  void Visit(std::uint32_t lo, std::uint32_t hi, const Box& box) {
    if (hi - lo <= kStoredKdTreeLeafSize) {
      for (std::uint32_t i = lo; i < hi; ++i) Consider(i);
      return;
    }
    const int axis = LongestAxis(box);
    const std::uint32_t middle = lo + (hi - lo) / 2;
    const float split = positions[3 * std::size_t(middle) + std::size_t(axis)];
    Consider(middle);
    Box left = box, right = box;
    left.hi[axis] = split;
    right.lo[axis] = split;
    const bool below = query[axis] < split;
    const Box& near_box = below ? left : right;
    const Box& far_box = below ? right : left;
    if (below) Visit(lo, middle, near_box);
    else Visit(middle + 1, hi, near_box);
    // <= lets points tied with the best through (ties go to the smaller index).
    if (SquaredDistanceToBox(query, far_box) <= best) {
      if (below) Visit(middle + 1, hi, far_box);
      else Visit(lo, middle, far_box);
    }
  }
};

template <typename Accept>
OrientedPointKdTree::Neighbour Run(const OrientedPoints& points, const Box& root, const float* query, float bound2, Accept accept) {
  if (points.size() == 0) return {};
  Search<Accept> search{points.positions.data(), query, accept};
  search.best = bound2;
  search.Visit(0, std::uint32_t(points.size()), root);
  if (search.best_index == OrientedPointKdTree::Neighbour::kNone) return {};
  return {search.best_index, search.best};
}

}  // namespace

std::vector<std::uint32_t> OrderForStoredKdTree(const OrientedPoints& points) {
  if (points.tangents.size() != points.positions.size()) throw ValueError("stored k-d tree: positions and tangents differ in length");
  if (points.size() >= OrientedPointKdTree::Neighbour::kNone) throw ValueError("stored k-d tree: too many points");
  std::vector<std::uint32_t> order(points.size());
  std::iota(order.begin(), order.end(), 0u);
  Order(points.positions, order.data(), order.data() + order.size(), PointsBox(points.positions));
  return order;
}

StoredKdTree::StoredKdTree(OrientedPoints points) : points_(std::move(points)) {
  if (points_.tangents.size() != points_.positions.size()) throw ValueError("stored k-d tree: positions and tangents differ in length");
  if (points_.size() >= Neighbour::kNone) throw ValueError("stored k-d tree: too many points");
  const Box box = PointsBox(points_.positions);
  std::copy(box.lo, box.lo + 3, root_box_);
  std::copy(box.hi, box.hi + 3, root_box_ + 3);
}

StoredKdTree::Neighbour StoredKdTree::Nearest(const float position[3]) const {
  const Box root{{root_box_[0], root_box_[1], root_box_[2]}, {root_box_[3], root_box_[4], root_box_[5]}};
  return Run(points_, root, position, std::numeric_limits<float>::max(), [](std::uint32_t) { return true; });
}

StoredKdTree::Neighbour StoredKdTree::NearestCompatible(const float position[3], const float tangent[3], float max_distance) const {
  const Box root{{root_box_[0], root_box_[1], root_box_[2]}, {root_box_[3], root_box_[4], root_box_[5]}};
  const float* tangents = points_.tangents.data();
  // Strictly closer than the bound, as OrientedPointKdTree: the bound's square, one step down.
  const float bound2 = std::nextafter(std::min(max_distance * max_distance, std::numeric_limits<float>::max()), 0.0f);
  return Run(points_, root, position, bound2, [&](std::uint32_t i) {
    const float* u = tangents + 3 * std::size_t(i);
    return u[0] * tangent[0] + u[1] * tangent[1] + u[2] * tangent[2] > 0;
  });
}

std::string StoredKdTree::CheckOrder() const {
  // Walk the tree as a search does and test every node's partition.
  struct Node {
    std::uint32_t lo, hi;
    Box box;
  };
  std::vector<Node> stack{{0, std::uint32_t(points_.size()), {{root_box_[0], root_box_[1], root_box_[2]}, {root_box_[3], root_box_[4], root_box_[5]}}}};
  const std::vector<float>& p = points_.positions;
  while (!stack.empty()) {
    const Node node = stack.back();
    stack.pop_back();
    if (node.hi - node.lo <= kStoredKdTreeLeafSize) continue;
    const int axis = LongestAxis(node.box);
    const std::uint32_t middle = node.lo + (node.hi - node.lo) / 2;
    const float split = p[3 * std::size_t(middle) + std::size_t(axis)];
    for (std::uint32_t i = node.lo; i < node.hi; ++i) {
      const float v = p[3 * std::size_t(i) + std::size_t(axis)];
      if ((i < middle && v > split) || (i > middle && v < split)) {
        return "point " + std::to_string(i) + " is on the wrong side of the split at point " + std::to_string(middle) + " (points " + std::to_string(node.lo) + " to " +
               std::to_string(node.hi) + ", axis " + std::to_string(axis) + ")";
      }
    }
    Box left = node.box, right = node.box;
    left.hi[axis] = split;
    right.lo[axis] = split;
    stack.push_back({node.lo, middle, left});
    stack.push_back({middle + 1, node.hi, right});
  }
  return {};
}

}  // namespace hair
