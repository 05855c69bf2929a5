// FLANN is included here only.
#include "index/oriented_point_kdtree.h"

#include <flann/algorithms/kdtree_single_index.h>
#include <flann/algorithms/dist.h>
#include <flann/util/result_set.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "base/errors.h"

namespace hair {
namespace {

using Distance = flann::L2_Simple<float>;
using Index = flann::KDTreeSingleIndex<Distance>;

// FLANN's result set interface, filtering by tangent: the tree prunes with worstDist(), which
// stays at the bound until a compatible point is seen, so the search is exact.
class NearestCompatibleResult : public flann::ResultSet<float> {
 public:
  NearestCompatibleResult(const float* tangents, const float* tangent, float bound) : tangents_(tangents), tangent_(tangent), best_(bound) {}
  bool full() const override { return true; }
  void addPoint(float squared_distance, size_t index) override {
    const float* u = tangents_ + 3 * index;
    if (u[0] * tangent_[0] + u[1] * tangent_[1] + u[2] * tangent_[2] <= 0) return;
    if (squared_distance < best_ || (index_ != kUnset && squared_distance == best_ && index < index_)) {
      best_ = squared_distance;
      index_ = index;
    }
  }
  // FLANN offers only points strictly closer than this: one step above the best lets ties through.
  float worstDist() const override { return index_ == kUnset ? best_ : std::nextafter(best_, std::numeric_limits<float>::max()); }
  OrientedPointKdTree::Neighbour result() const {
    if (index_ == kUnset) return {};
    return {static_cast<std::uint32_t>(index_), best_};
  }

 private:
  static constexpr size_t kUnset = std::numeric_limits<size_t>::max();
  const float* tangents_;
  const float* tangent_;
  float best_;
  size_t index_ = kUnset;
};

// Nearest without a filter, ties to the smaller index (FLANN's own 1-NN result set keeps the first
// point seen, which depends on the tree).
class NearestResult : public flann::ResultSet<float> {
 public:
  bool full() const override { return true; }
  void addPoint(float squared_distance, size_t index) override {
    if (squared_distance < best_ || (squared_distance == best_ && index < index_)) {
      best_ = squared_distance;
      index_ = index;
    }
  }
  float worstDist() const override { return best_ == std::numeric_limits<float>::max() ? best_ : std::nextafter(best_, std::numeric_limits<float>::max()); }
  size_t index_ = std::numeric_limits<size_t>::max();
  float best_ = std::numeric_limits<float>::max();
};

}  // namespace

struct OrientedPointKdTree::Impl {
  OrientedPoints points;
  std::unique_ptr<Index> index;

  flann::Matrix<float> Dataset() { return flann::Matrix<float>(points.positions.data(), points.size(), 3); }
};

OrientedPointKdTree::OrientedPointKdTree(OrientedPoints points, int leaf_size) : impl_(std::make_unique<Impl>()) {
  if (points.tangents.size() != points.positions.size()) throw ValueError("k-d tree: positions and tangents differ in length");
  if (points.size() >= Neighbour::kNone) throw ValueError("k-d tree: too many points");
  if (leaf_size < 1) throw ValueError("k-d tree: the leaf size must be positive");
  impl_->points = std::move(points);
  if (impl_->points.size() == 0) return;
  impl_->index = std::make_unique<Index>(impl_->Dataset(), flann::KDTreeSingleIndexParams(leaf_size, /*reorder=*/true));
  impl_->index->buildIndex();
}

OrientedPointKdTree::OrientedPointKdTree(OrientedPoints points, std::span<const std::uint8_t> serialised, const std::string& name) : impl_(std::make_unique<Impl>()) {
  if (points.tangents.size() != points.positions.size()) throw ValueError("k-d tree: positions and tangents differ in length");
  impl_->points = std::move(points);
  if (impl_->points.size() == 0) return;
  if (serialised.empty()) throw FormatError(name + ": the k-d tree is empty but there are " + std::to_string(impl_->points.size()) + " points");
  // FLANN reads from a FILE*; fmemopen gives one over the bytes.
  std::FILE* stream = fmemopen(const_cast<std::uint8_t*>(serialised.data()), serialised.size(), "rb");
  if (!stream) throw IoError(name + ": cannot open the k-d tree bytes as a stream");
  try {
    impl_->index = std::make_unique<Index>(impl_->Dataset(), flann::KDTreeSingleIndexParams());
    impl_->index->loadIndex(stream);
  } catch (const std::exception& e) {
    std::fclose(stream);
    throw FormatError(name + ": not a FLANN k-d tree over these points (" + e.what() + ")");
  }
  std::fclose(stream);
  if (impl_->index->size() != impl_->points.size() || impl_->index->veclen() != 3) {
    throw FormatError(name + ": the k-d tree holds " + std::to_string(impl_->index->size()) + " points; expected " + std::to_string(impl_->points.size()));
  }
}

OrientedPointKdTree::~OrientedPointKdTree() = default;
OrientedPointKdTree::OrientedPointKdTree(OrientedPointKdTree&&) noexcept = default;
OrientedPointKdTree& OrientedPointKdTree::operator=(OrientedPointKdTree&&) noexcept = default;

std::vector<std::uint8_t> OrientedPointKdTree::Serialize() const {
  if (!impl_->index) return {};
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* stream = open_memstream(&buffer, &size);
  if (!stream) throw IoError("k-d tree: cannot open a memory stream");
  impl_->index->saveIndex(stream);
  std::fclose(stream);
  std::vector<std::uint8_t> bytes(buffer, buffer + size);
  std::free(buffer);
  return bytes;
}

OrientedPointKdTree::Neighbour OrientedPointKdTree::Nearest(const float position[3]) const {
  if (!impl_->index) return {};
  NearestResult result;
  impl_->index->findNeighbors(result, position, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
  return {static_cast<std::uint32_t>(result.index_), result.best_};
}

OrientedPointKdTree::Neighbour OrientedPointKdTree::NearestCompatible(const float position[3], const float tangent[3], float max_distance) const {
  if (!impl_->index) return {};
  const float bound = max_distance >= 1e18f ? std::numeric_limits<float>::max() : max_distance * max_distance;
  NearestCompatibleResult result(impl_->points.tangents.data(), tangent, bound);
  impl_->index->findNeighbors(result, position, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
  return result.result();
}

const OrientedPoints& OrientedPointKdTree::points() const { return impl_->points; }

}  // namespace hair
