// A small analytic hair model for demos, tests and benchmarks: strands rooted on the upper half
// of a head-sized sphere in the canonical frame, growing out along the normal and bending down
// under gravity. Deterministic for a seed (no std:: distributions, whose output varies by
// library). The full procedural hairstyle generator is `hairindex synth`.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "formats/hair_model.h"
#include "formats/oriented_points.h"

namespace hair {

struct ExampleModelOptions {
  /// Number of strands.
  int num_strands = 1000;
  /// Vertices per strand (at least 2).
  int vertices_per_strand = 32;
  /// Strand length, metres.
  float length = 0.15f;
  /// Head sphere radius, metres; centre at (0, 1.72, 0).
  float head_radius = 0.1f;
  /// Random seed for root placement and length jitter.
  std::uint64_t seed = 1;
  /// Fill per-vertex colour (root dark, tip light) and thickness (80 microns at the root).
  bool with_attributes = true;

  /// Throws ValueError for out-of-range values.
  void Check() const;
};

HairModel MakeExampleHairModel(const ExampleModelOptions& options);

/// SplitMix64: a tiny deterministic generator that every test and generator here shares.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Standard normal (Box-Muller).
  double Gaussian() {
    const double u = std::max(Uniform(), 1e-300), v = Uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
  }

 private:
  std::uint64_t state_;
};

/// `count` points uniform in the cube [-extent, extent]^3 with uniformly random unit tangents:
/// the random sets the nearest-neighbour and strand-distance tests compare against brute force.
OrientedPoints RandomOrientedPoints(std::size_t count, std::uint64_t seed, float extent);

}  // namespace hair
