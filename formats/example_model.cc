#include "formats/example_model.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "base/errors.h"

namespace hair {

void ExampleModelOptions::Check() const {
  if (num_strands < 1 || num_strands > 10'000'000) throw ValueError("example model: strands must be in [1, 10^7]");
  if (vertices_per_strand < 2 || vertices_per_strand > 10'000) throw ValueError("example model: vertices per strand must be in [2, 10^4]");
  if (!(length > 0) || !(head_radius > 0)) throw ValueError("example model: length and head radius must be positive");
}

HairModel MakeExampleHairModel(const ExampleModelOptions& options) {
  options.Check();
  SplitMix64 random(options.seed);
  HairModel model;
  const std::size_t n = static_cast<std::size_t>(options.vertices_per_strand);
  model.Reserve(options.num_strands, options.num_strands * n);
  if (options.with_attributes) {
    model.colors.reserve(3 * options.num_strands * n);
    model.thickness.reserve(options.num_strands * n);
  }
  const float centre[3] = {0.0f, 1.72f, 0.0f};
  std::vector<float> strand(3 * n);
  for (int s = 0; s < options.num_strands; ++s) {
    // Uniform by area on the cap above 20 degrees below the equator.
    const double cos_polar = random.Uniform(-0.34, 1.0);
    const double azimuth = random.Uniform(0.0, 2.0 * std::numbers::pi);
    const double sin_polar = std::sqrt(1.0 - cos_polar * cos_polar);
    const float normal[3] = {static_cast<float>(sin_polar * std::sin(azimuth)), static_cast<float>(cos_polar),
                             static_cast<float>(sin_polar * std::cos(azimuth))};
    const float length = options.length * static_cast<float>(random.Uniform(0.8, 1.2));
    const float step = length / static_cast<float>(n - 1);
    float position[3], direction[3];
    for (int k = 0; k < 3; ++k) {
      position[k] = centre[k] + options.head_radius * normal[k];
      direction[k] = normal[k];
    }
    for (std::size_t v = 0; v < n; ++v) {
      for (int k = 0; k < 3; ++k) strand[3 * v + k] = position[k];
      // Bend towards gravity, then renormalise: a strand that leaves along the normal and falls.
      direction[1] -= 0.25f;
      const float norm = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
      for (int k = 0; k < 3; ++k) {
        direction[k] /= norm;
        position[k] += step * direction[k];
      }
      // Keep outside the head sphere.
      float offset[3] = {position[0] - centre[0], position[1] - centre[1], position[2] - centre[2]};
      const float r = std::sqrt(offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]);
      const float min_r = options.head_radius * 1.02f;
      if (r < min_r) for (int k = 0; k < 3; ++k) position[k] = centre[k] + offset[k] * (min_r / r);
      if (options.with_attributes) {
        const float t = static_cast<float>(v) / static_cast<float>(n - 1);
        model.colors.insert(model.colors.end(), {0.20f + 0.25f * t, 0.12f + 0.15f * t, 0.06f + 0.08f * t});
        model.thickness.push_back(80e-6f * (1.0f - 0.7f * t));
      }
    }
    model.AddStrand(strand);
  }
  return model;
}

OrientedPoints RandomOrientedPoints(std::size_t count, std::uint64_t seed, float extent) {
  SplitMix64 random(seed);
  OrientedPoints points;
  for (std::size_t i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) points.positions.push_back(float(random.Uniform(-extent, extent)));
    float t[3] = {float(random.Uniform(-1, 1)), float(random.Uniform(-1, 1)), float(random.Uniform(-1, 1))};
    const float length = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (float& c : t) c /= length;
    points.tangents.insert(points.tangents.end(), t, t + 3);
  }
  return points;
}

}  // namespace hair
