// AMD TressFX .tfx, versions 3 and 4 (read only). Both start with a float32 version and uint32
// strand and vertices-per-strand counts; every strand has the same vertex count.
//   v3: uint32 byte offset of the float32 xyz positions at 0x90.
//   v4: uint32 byte offset of the float32 xyzw positions at 0x0c (w is inverse mass; dropped).
#include <limits>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {

HairModel ReadTressFx(std::span<const std::uint8_t> bytes, const std::string& name) {
  ByteReader reader(bytes, name);
  const float version = reader.Read<float>("version (float32)");
  if (version != 3.0f && version != 4.0f) {
    reader.Fail(0, "version is " + std::to_string(version) + "; expected 3.0 or 4.0");
  }
  const std::uint32_t num_strands = reader.Read<std::uint32_t>("strand count (uint32)");
  const std::uint32_t vertices_per_strand = reader.Read<std::uint32_t>("vertices per strand (uint32)");
  if (vertices_per_strand < 1) reader.Fail(8, "vertices per strand is 0; expected at least 1");
  std::size_t stride = 0;
  std::uint32_t position_offset = 0;
  std::size_t header_end = 0;
  if (version == 3.0f) {
    reader.Seek(0x90, "v3 position offset field");
    position_offset = reader.Read<std::uint32_t>("v3 position offset (uint32 at 0x90)");
    stride = 12;
    header_end = 0x94;
  } else {
    position_offset = reader.Read<std::uint32_t>("v4 position offset (uint32 at 0x0c)");
    stride = 16;
    header_end = 0x10;
  }
  if (position_offset < header_end) {
    reader.Fail(header_end - 4, "position offset " + std::to_string(position_offset) + " lies inside the header");
  }
  reader.Seek(position_offset, "position offset");
  const std::uint64_t total = std::uint64_t(num_strands) * vertices_per_strand;
  if (total > std::numeric_limits<std::uint32_t>::max()) reader.Fail(4, "more than 2^32 vertices");
  reader.RequireElements(total, stride, "vertex positions");

  HairModel model;
  model.points.resize(total * 3);
  model.strand_offsets.resize(std::size_t(num_strands) + 1);
  for (std::uint32_t s = 0; s < num_strands; ++s) model.strand_offsets[s + 1] = (s + 1) * vertices_per_strand;
  if (stride == 12) {
    reader.ReadArray(model.points.data(), model.points.size(), "vertex positions (float32 xyz)", true);
  } else {
    float xyzw[4];
    for (std::uint64_t v = 0; v < total; ++v) {
      reader.ReadArray(xyzw, 4, "vertex position (float32 xyzw)", true);
      model.points[3 * v + 0] = xyzw[0];
      model.points[3 * v + 1] = xyzw[1];
      model.points[3 * v + 2] = xyzw[2];
    }
  }
  return model;
}

}  // namespace hair
