// Helpers shared by the formats tests: the third-party data folder and small fixtures.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "formats/example_model.h"
#include "formats/hair_model.h"

namespace hair::testing {

/// ../shared/data (or $HAIR_SHARED_DATA_DIR); empty when absent.
inline std::filesystem::path SharedDataDir() {
  const char* env = std::getenv("HAIR_SHARED_DATA_DIR");
  std::filesystem::path dir = env ? env : HAIR_SHARED_DATA_DIR;
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::filesystem::path();
}

#define HAIR_REQUIRE_SHARED_DATA(dir)                                                            \
  const std::filesystem::path dir = ::hair::testing::SharedDataDir();                           \
  if (dir.empty()) GTEST_SKIP() << "../shared/data is absent: third-party data tests skipped"

inline std::span<const std::uint8_t> AsBytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

/// A small model with every attribute, strands of varying length and one single-vertex strand.
inline HairModel MakeSmallModel(bool with_attributes = true) {
  ExampleModelOptions options;
  options.num_strands = 12;
  options.vertices_per_strand = 7;
  options.with_attributes = with_attributes;
  HairModel model = MakeExampleHairModel(options);
  // Vary the lengths: drop vertices from some strands by rebuilding.
  HairModel varied;
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    const std::uint32_t keep = s == 3 ? 1 : model.strand_size(s) - static_cast<std::uint32_t>(s % 4);
    const std::uint32_t b = model.strand_begin(s);
    varied.AddStrand(std::span<const float>(model.points.data() + 3 * b, 3 * keep));
    if (with_attributes) {
      varied.colors.insert(varied.colors.end(), model.colors.begin() + 3 * b, model.colors.begin() + 3 * (b + keep));
      varied.thickness.insert(varied.thickness.end(), model.thickness.begin() + b, model.thickness.begin() + b + keep);
      for (std::uint32_t v = 0; v < keep; ++v) varied.transparency.push_back(0.1f * static_cast<float>(v % 5));
    }
  }
  return varied;
}

}  // namespace hair::testing
