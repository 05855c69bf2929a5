// CT2Hair .bin: int32 strand count; per strand int32 vertex count, then per vertex 7 float32
// (position xyz, tangent xyz, label). Positions are kept; tangent and label are checked for
// finiteness and dropped (tangents are recomputed wherever they are needed).
#include <array>
#include <limits>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {

HairModel ReadCt2HairBin(std::span<const std::uint8_t> bytes, const std::string& name) {
  ByteReader reader(bytes, name);
  const std::int32_t num_strands = reader.Read<std::int32_t>("strand count (int32)");
  if (num_strands < 0) reader.Fail(0, "strand count is " + std::to_string(num_strands) + "; expected 0 or more");
  reader.RequireElements(static_cast<std::uint64_t>(num_strands), 4 + 28, "strands");
  HairModel model;
  model.strand_offsets.reserve(static_cast<std::size_t>(num_strands) + 1);
  model.points.reserve(reader.remaining() / 28 * 3);
  std::array<float, 7> record;
  for (std::int32_t s = 0; s < num_strands; ++s) {
    const std::size_t at = reader.offset();
    const std::int32_t count = reader.Read<std::int32_t>("strand vertex count (int32)");
    if (count < 1) {
      reader.Fail(at, "strand " + std::to_string(s) + " has " + std::to_string(count) + " vertices; expected at least 1");
    }
    reader.RequireElements(static_cast<std::uint64_t>(count), 28, "vertices (7 x float32)");
    for (std::int32_t v = 0; v < count; ++v) {
      reader.ReadArray(record.data(), 7, "vertex record (float32 x 7)", true);
      model.points.insert(model.points.end(), record.begin(), record.begin() + 3);
    }
    if (model.num_points() > std::numeric_limits<std::uint32_t>::max()) reader.Fail(at, "more than 2^32 vertices");
    model.strand_offsets.push_back(static_cast<std::uint32_t>(model.num_points()));
  }
  return model;
}

}  // namespace hair
