// The best K so far, shared by the workers of a ranking (3D and 2D retrieval).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

namespace hair {

// Its K-th distance only falls: workers read it to give up on candidates early.
class TopK {
 public:
  explicit TopK(std::size_t k) : k_(k) {}
  double Threshold() const { return threshold_.load(std::memory_order_relaxed); }
  void Offer(std::size_t index, double distance) {
    std::lock_guard lock(mutex_);
    const std::pair<double, std::size_t> entry{distance, index};
    if (best_.size() == k_ && !(entry < best_.back())) return;
    best_.insert(std::upper_bound(best_.begin(), best_.end(), entry), entry);
    if (best_.size() > k_) best_.pop_back();
    // Candidates tied with the K-th are still evaluated (ties go to the smaller index).
    if (best_.size() == k_) threshold_.store(best_.back().first, std::memory_order_relaxed);
  }
  std::vector<std::pair<double, std::size_t>> Sorted() const { return best_; }

 private:
  std::size_t k_;
  std::mutex mutex_;
  std::vector<std::pair<double, std::size_t>> best_;
  std::atomic<double> threshold_{std::numeric_limits<double>::infinity()};
};


}  // namespace hair
