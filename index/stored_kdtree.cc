#include "index/stored_kdtree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "base/errors.h"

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

// The split axes of the internal nodes, numbered as a heap (root 1, children 2n and 2n + 1): the
// search reads them instead of recomputing each node's box (a style is searched ~1,500 times).
// A node at depth d holds at most n / 2^d points and its number is below 2^(d + 1), so an internal
// node's (more than 8 points) is below n / 4: `axes` holds n / 4 + 2.
void ComputeAxes(const std::vector<float>& positions, std::uint32_t lo, std::uint32_t hi, const Box& box, std::size_t node, std::vector<std::uint8_t>& axes) {
  if (hi - lo <= kStoredKdTreeLeafSize) return;
  const int axis = LongestAxis(box);
  axes[node] = std::uint8_t(axis);
  const std::uint32_t middle = lo + (hi - lo) / 2;
  const float split = positions[3 * std::size_t(middle) + std::size_t(axis)];
  Box left = box, right = box;
  left.hi[axis] = split;
  right.lo[axis] = split;
  ComputeAxes(positions, lo, middle, left, 2 * node, axes);
  ComputeAxes(positions, middle + 1, hi, right, 2 * node + 1, axes);
}

// The search, for one query; `accept` filters candidate points by index. A node's box is known only
// by the query's offsets from it per axis (zero inside), updated at each split: the squared
// distance to a far box is the float sum of their squares, as from the box itself.
template <typename Accept>
struct Search {
  const float* positions;
  const std::uint8_t* axes;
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

  void Visit(std::uint32_t lo, std::uint32_t hi, std::size_t node, float* offset) {
    if (hi - lo <= kStoredKdTreeLeafSize) {
      for (std::uint32_t i = lo; i < hi; ++i) Consider(i);
      return;
    }
    const int axis = axes[node];
    const std::uint32_t middle = lo + (hi - lo) / 2;
    const float split = positions[3 * std::size_t(middle) + std::size_t(axis)];
    Consider(middle);
    const bool below = query[axis] < split;
    if (below) Visit(lo, middle, 2 * node, offset);
    else Visit(middle + 1, hi, 2 * node + 1, offset);
    // The far half: the query is split - q (or q - split) from it along the axis.
    const float saved = offset[axis];
    offset[axis] = below ? split - query[axis] : query[axis] - split;
    const float d2 = offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2];
    // <= lets points tied with the best through (ties go to the smaller index).
    if (d2 <= best) {
      if (below) Visit(middle + 1, hi, 2 * node + 1, offset);
      else Visit(lo, middle, 2 * node, offset);
    }
    offset[axis] = saved;
  }
};

template <typename Accept>
OrientedPointKdTree::Neighbour Run(const OrientedPoints& points, const std::vector<std::uint8_t>& axes, const Box& root, const float* query, float bound2, Accept accept) {
  if (points.size() == 0) return {};
  Search<Accept> search{points.positions.data(), axes.data(), query, accept};
  search.best = bound2;
  float offset[3];
  for (int k = 0; k < 3; ++k) offset[k] = query[k] < root.lo[k] ? root.lo[k] - query[k] : (query[k] > root.hi[k] ? query[k] - root.hi[k] : 0.0f);
  // Nothing within the bound when the root box is beyond it.
  if (offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2] > bound2 && bound2 < std::numeric_limits<float>::max()) return {};
  search.Visit(0, std::uint32_t(points.size()), 1, offset);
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
  axes_.assign(points_.size() / 4 + 2, 0);
  ComputeAxes(points_.positions, 0, std::uint32_t(points_.size()), box, 1, axes_);
}

StoredKdTree::Neighbour StoredKdTree::Nearest(const float position[3]) const {
  const Box root{{root_box_[0], root_box_[1], root_box_[2]}, {root_box_[3], root_box_[4], root_box_[5]}};
  return Run(points_, axes_, root, position, std::numeric_limits<float>::max(), [](std::uint32_t) { return true; });
}

StoredKdTree::Neighbour StoredKdTree::NearestCompatible(const float position[3], const float tangent[3], float max_distance) const {
  const Box root{{root_box_[0], root_box_[1], root_box_[2]}, {root_box_[3], root_box_[4], root_box_[5]}};
  const float* tangents = points_.tangents.data();
  // Strictly closer than the bound, as OrientedPointKdTree: the bound's square, one step down.
  const float bound2 = std::nextafter(std::min(max_distance * max_distance, std::numeric_limits<float>::max()), 0.0f);
  return Run(points_, axes_, root, position, bound2, [&](std::uint32_t i) {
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
