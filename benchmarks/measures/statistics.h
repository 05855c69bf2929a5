// The summary statistics the accuracy measures report (0 for an empty sample).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace hair::measures {

inline double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

/// The element of rank floor(q n), q in [0, 1].
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

/// The upper median (rank floor(n / 2)).
inline double Median(std::vector<double> v) { return Quantile(std::move(v), 0.5); }

}  // namespace hair::measures
