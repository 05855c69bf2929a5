// Cem Yuksel's .hair (www.cemyuksel.com/research/hairmodels): a 128-byte header, then the
// arrays its bit field announces, in the order segments, points, thickness, transparency, colour.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <limits>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

constexpr std::uint32_t kHasSegments = 1u << 0;
constexpr std::uint32_t kHasPoints = 1u << 1;
constexpr std::uint32_t kHasThickness = 1u << 2;
constexpr std::uint32_t kHasTransparency = 1u << 3;
constexpr std::uint32_t kHasColor = 1u << 4;
constexpr std::uint32_t kKnownBits = 0x1f;
constexpr std::size_t kHeaderSize = 128;
constexpr std::size_t kInfoSize = 88;

bool AllEqual(const std::vector<float>& values, std::size_t stride) {
  for (std::size_t i = stride; i < values.size(); ++i) {
    if (values[i] != values[i % stride]) return false;
  }
  return true;
}

}  // namespace

HairModel ReadCemYukselHair(std::span<const std::uint8_t> bytes, const std::string& name) {
  ByteReader reader(bytes, name);
  if (bytes.size() < 4) reader.Fail(0, "expected the magic \"HAIR\" (4 bytes)");
  // Some research tools write the magic in lowercase; accept it in any case.
  for (int i = 0; i < 4; ++i) {
    if (std::toupper(bytes[i]) != "HAIR"[i]) reader.Fail(0, "expected the magic \"HAIR\"");
  }
  reader.Skip(4, "magic");
  const std::uint32_t num_strands = reader.Read<std::uint32_t>("strand count (uint32)");
  const std::uint32_t num_points = reader.Read<std::uint32_t>("point count (uint32)");
  const std::size_t flags_at = reader.offset();
  const std::uint32_t flags = reader.Read<std::uint32_t>("array bit field (uint32)");
  const std::uint32_t default_segments = reader.Read<std::uint32_t>("default segment count (uint32)");
  HairModel model;
  model.defaults.thickness = reader.ReadFiniteFloat("default thickness (float32)");
  model.defaults.transparency = reader.ReadFiniteFloat("default transparency (float32)");
  for (float& c : model.defaults.color) c = reader.ReadFiniteFloat("default colour (float32)");
  reader.Skip(kInfoSize, "file information (88 bytes)");

  if (flags & ~kKnownBits) reader.Fail(flags_at, "array bit field has unknown bits set (expected only bits 0 to 4)");
  if (!(flags & kHasPoints)) reader.Fail(flags_at, "the points array (bit 1) is absent; a hair file needs positions");
  if (model.defaults.thickness < 0) reader.Fail(20, "default thickness is negative");

  // Sizes of everything announced, before anything is allocated.
  std::uint64_t needed = 0;
  if (flags & kHasSegments) needed += 2ull * num_strands;
  needed += 12ull * num_points;
  if (flags & kHasThickness) needed += 4ull * num_points;
  if (flags & kHasTransparency) needed += 4ull * num_points;
  if (flags & kHasColor) needed += 12ull * num_points;
  if (needed > reader.remaining()) {
    reader.Fail(kHeaderSize, "header announces " + std::to_string(num_strands) + " strands and " +
                                 std::to_string(num_points) + " points (" + std::to_string(needed) +
                                 " bytes of arrays), but only " + std::to_string(reader.remaining()) +
                                 " bytes follow the header");
  }

  if (!(flags & kHasSegments) && std::uint64_t(num_strands) * (std::uint64_t(default_segments) + 1) != num_points) {
    // Without a segment array the strand count is bounded by nothing but this product: check
    // it before allocating one offset per strand.
    reader.Fail(8, "point count is " + std::to_string(num_points) + " but " + std::to_string(num_strands) + " strands of " +
                       std::to_string(default_segments) + " default segments need " +
                       std::to_string(std::uint64_t(num_strands) * (std::uint64_t(default_segments) + 1)));
  }
  model.strand_offsets.resize(static_cast<std::size_t>(num_strands) + 1);
  std::uint64_t total = 0;
  if (flags & kHasSegments) {
    std::vector<std::uint16_t> segments(num_strands);
    reader.ReadArray(segments.data(), segments.size(), "segment counts (uint16)", false);
    for (std::uint32_t s = 0; s < num_strands; ++s) {
      total += std::uint64_t(segments[s]) + 1;
      model.strand_offsets[s + 1] = static_cast<std::uint32_t>(std::min<std::uint64_t>(total, UINT32_MAX));
    }
  } else {
    if (default_segments >= std::numeric_limits<std::uint16_t>::max() + 1u) {
      reader.Fail(16, "default segment count " + std::to_string(default_segments) + " exceeds 65535");
    }
    for (std::uint32_t s = 0; s < num_strands; ++s) {
      total += std::uint64_t(default_segments) + 1;
      model.strand_offsets[s + 1] = static_cast<std::uint32_t>(std::min<std::uint64_t>(total, UINT32_MAX));
    }
  }
  if (total != num_points) {
    reader.Fail(8, "point count is " + std::to_string(num_points) + " but the strands' segment counts add up to " +
                       std::to_string(total) + " points");
  }
  model.points.resize(3ull * num_points);
  reader.ReadArray(model.points.data(), model.points.size(), "points (float32 xyz)", true);
  if (flags & kHasThickness) {
    model.thickness.resize(num_points);
    const std::size_t at = reader.offset();
    reader.ReadArray(model.thickness.data(), num_points, "thickness (float32)", true);
    for (std::uint32_t i = 0; i < num_points; ++i) {
      if (model.thickness[i] < 0) reader.Fail(at + 4ull * i, "thickness " + std::to_string(i) + " is negative");
    }
  }
  if (flags & kHasTransparency) {
    model.transparency.resize(num_points);
    reader.ReadArray(model.transparency.data(), num_points, "transparency (float32)", true);
  }
  if (flags & kHasColor) {
    model.colors.resize(3ull * num_points);
    reader.ReadArray(model.colors.data(), model.colors.size(), "colour (float32 rgb)", true);
  }
  return model;
}

std::string WriteCemYukselHair(const HairModel& model) {
  if (model.num_strands() > UINT32_MAX || model.num_points() > UINT32_MAX) throw ValueError(".hair holds at most 2^32-1 strands and points");
  // Uniform per-vertex attributes go into the header defaults; uniform strands drop the segment
  // array. This keeps files small and makes read -> write -> read lossless both ways.
  std::uint32_t uniform_segments = model.num_strands() > 0 ? model.strand_size(0) - 1 : 0;
  bool segments_uniform = true;
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    const std::uint32_t segments = model.strand_size(s) - 1;
    if (segments > std::numeric_limits<std::uint16_t>::max()) {
      throw ValueError("strand " + std::to_string(s) + " has " + std::to_string(segments) +
                       " segments; .hair stores at most 65535 per strand");
    }
    segments_uniform = segments_uniform && segments == uniform_segments;
  }
  HairModel::Defaults defaults = model.defaults;
  const bool thickness_array = model.has_thickness() && !AllEqual(model.thickness, 1);
  const bool transparency_array = model.has_transparency() && !AllEqual(model.transparency, 1);
  const bool color_array = model.has_colors() && !AllEqual(model.colors, 3);
  if (model.has_thickness() && !thickness_array) defaults.thickness = model.thickness[0];
  if (model.has_transparency() && !transparency_array) defaults.transparency = model.transparency[0];
  if (model.has_colors() && !color_array) defaults.color = {model.colors[0], model.colors[1], model.colors[2]};

  std::uint32_t flags = kHasPoints;
  if (!segments_uniform) flags |= kHasSegments;
  if (thickness_array) flags |= kHasThickness;
  if (transparency_array) flags |= kHasTransparency;
  if (color_array) flags |= kHasColor;

  ByteWriter writer;
  writer.Reserve(kHeaderSize + 2 * model.num_strands() + 28 * model.num_points());
  writer.WriteBytes("HAIR", 4);
  writer.Write<std::uint32_t>(static_cast<std::uint32_t>(model.num_strands()));
  writer.Write<std::uint32_t>(static_cast<std::uint32_t>(model.num_points()));
  writer.Write<std::uint32_t>(flags);
  writer.Write<std::uint32_t>(segments_uniform ? uniform_segments : 0);
  writer.Write<float>(defaults.thickness);
  writer.Write<float>(defaults.transparency);
  for (float c : defaults.color) writer.Write<float>(c);
  char info[kInfoSize] = {};
  std::strncpy(info, "hair-toolkit", kInfoSize - 1);
  writer.WriteBytes(info, kInfoSize);
  if (flags & kHasSegments) {
    for (std::size_t s = 0; s < model.num_strands(); ++s) writer.Write<std::uint16_t>(static_cast<std::uint16_t>(model.strand_size(s) - 1));
  }
  writer.WriteArray(model.points.data(), model.points.size());
  if (flags & kHasThickness) writer.WriteArray(model.thickness.data(), model.thickness.size());
  if (flags & kHasTransparency) writer.WriteArray(model.transparency.data(), model.transparency.size());
  if (flags & kHasColor) writer.WriteArray(model.colors.data(), model.colors.size());
  return std::move(writer.bytes());
}

}  // namespace hair
