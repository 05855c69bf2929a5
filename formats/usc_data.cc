// USC-HairSalon .data: int32 strand count; per strand int32 vertex count, then float32 xyz.
#include <cstring>
#include <limits>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {

HairModel ReadUscData(std::span<const std::uint8_t> bytes, const std::string& name) {
  ByteReader reader(bytes, name);
  const std::int32_t num_strands = reader.Read<std::int32_t>("strand count (int32)");
  if (num_strands < 0) reader.Fail(0, "strand count is " + std::to_string(num_strands) + "; expected 0 or more");
  // Each strand takes at least 16 bytes (a count and one vertex).
  reader.RequireElements(static_cast<std::uint64_t>(num_strands), 16, "strands");

  // First pass over the counts only: validates the layout and sizes the arrays exactly.
  std::uint64_t total_points = 0;
  {
    ByteReader scan = reader;
    for (std::int32_t s = 0; s < num_strands; ++s) {
      const std::size_t at = scan.offset();
      const std::int32_t count = scan.Read<std::int32_t>("strand vertex count (int32)");
      if (count < 1) {
        scan.Fail(at, "strand " + std::to_string(s) + " has " + std::to_string(count) +
                          " vertices; expected at least 1");
      }
      scan.RequireElements(static_cast<std::uint64_t>(count), 12, "vertices (3 x float32)");
      scan.Skip(static_cast<std::uint64_t>(count) * 12, "vertices");
      total_points += static_cast<std::uint64_t>(count);
    }
    if (total_points > std::numeric_limits<std::uint32_t>::max()) scan.Fail(4, "more than 2^32 vertices");
  }

  HairModel model;
  model.points.resize(total_points * 3);
  model.strand_offsets.resize(static_cast<std::size_t>(num_strands) + 1);
  std::size_t vertex = 0;
  for (std::int32_t s = 0; s < num_strands; ++s) {
    const auto count = static_cast<std::size_t>(reader.Read<std::int32_t>("strand vertex count (int32)"));
    reader.ReadArray(model.points.data() + 3 * vertex, 3 * count, "vertex coordinates (float32)", true);
    vertex += count;
    model.strand_offsets[s + 1] = static_cast<std::uint32_t>(vertex);
  }
  return model;
}

std::string WriteUscData(const HairModel& model) {
  if (model.num_strands() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw ValueError("USC .data holds at most 2^31-1 strands");
  }
  ByteWriter writer;
  writer.Reserve(4 + 4 * model.num_strands() + 12 * model.num_points());
  writer.Write<std::int32_t>(static_cast<std::int32_t>(model.num_strands()));
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    writer.Write<std::int32_t>(static_cast<std::int32_t>(model.strand_size(s)));
    writer.WriteArray(model.point(model.strand_begin(s)), 3 * model.strand_size(s));
  }
  return std::move(writer.bytes());
}

}  // namespace hair
