// NumPy .npy strand arrays (read only): a C-order float32 or float64 array of shape
// (strands, vertices, 3), as research code saves them (format versions 1.0, 2.0 and 3.0).
#include <charconv>
#include <cstring>
#include <limits>
#include <string_view>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

// The value of 'key' in the header dict, as raw text up to the next top-level comma or brace.
std::string_view DictValue(std::string_view dict, std::string_view key) {
  std::string quoted;  // Built by appends: GCC 12 warns (-Wrestrict, falsely) on "'" + key + "'".
  quoted.reserve(key.size() + 2);
  quoted.append(1, '\'').append(key).append(1, '\'');
  const std::size_t at = dict.find(quoted);
  if (at == std::string_view::npos) return {};
  std::size_t pos = dict.find(':', at + quoted.size());
  if (pos == std::string_view::npos) return {};
  ++pos;
  while (pos < dict.size() && dict[pos] == ' ') ++pos;
  std::size_t end = pos;
  int depth = 0;
  while (end < dict.size()) {
    const char c = dict[end];
    if (c == '(') ++depth;
    if (c == ')') {
      if (depth == 0) break;
      --depth;
      if (depth == 0) {
        ++end;
        break;
      }
    }
    if (depth == 0 && (c == ',' || c == '}')) break;
    ++end;
  }
  return dict.substr(pos, end - pos);
}

}  // namespace

HairModel ReadNumpyStrands(std::span<const std::uint8_t> bytes, const std::string& name) {
  ByteReader reader(bytes, name);
  if (bytes.size() < 6 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0) reader.Fail(0, "expected the magic \"\\x93NUMPY\"");
  reader.Skip(6, "magic");
  const std::uint8_t major = reader.Read<std::uint8_t>("major version");
  reader.Read<std::uint8_t>("minor version");
  std::uint32_t header_length = 0;
  if (major == 1) header_length = reader.Read<std::uint16_t>("header length (uint16)");
  else if (major == 2 || major == 3) header_length = reader.Read<std::uint32_t>("header length (uint32)");
  else reader.Fail(6, "format version " + std::to_string(major) + " is not 1, 2 or 3");
  reader.RequireElements(header_length, 1, "header bytes");
  const std::size_t header_at = reader.offset();
  const std::string_view dict(reinterpret_cast<const char*>(bytes.data()) + header_at, header_length);
  reader.Skip(header_length, "header");

  const std::string_view descr = DictValue(dict, "descr");
  std::size_t scalar = 0;
  if (descr == "'<f4'" || descr == "'float32'") scalar = 4;
  else if (descr == "'<f8'" || descr == "'float64'") scalar = 8;
  else reader.Fail(header_at, "dtype " + std::string(descr) + " is not little-endian float32 or float64");
  if (DictValue(dict, "fortran_order") != "False") reader.Fail(header_at, "only C-order arrays are read (fortran_order must be False)");
  std::string_view shape = DictValue(dict, "shape");
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')') reader.Fail(header_at, "the header has no shape tuple");
  shape = shape.substr(1, shape.size() - 2);
  std::uint64_t dims[3] = {0, 0, 0};
  int num_dims = 0;
  for (std::size_t pos = 0; pos < shape.size();) {
    while (pos < shape.size() && (shape[pos] == ' ' || shape[pos] == ',')) ++pos;
    if (pos >= shape.size()) break;
    if (num_dims == 3) reader.Fail(header_at, "shape has more than 3 dimensions; expected (strands, vertices, 3)");
    const auto result = std::from_chars(shape.data() + pos, shape.data() + shape.size(), dims[num_dims]);
    if (result.ec != std::errc()) reader.Fail(header_at, "shape holds a value that is not a non-negative integer");
    pos = static_cast<std::size_t>(result.ptr - shape.data());
    ++num_dims;
  }
  if (num_dims != 3 || dims[2] != 3 || dims[1] < 1) reader.Fail(header_at, "shape must be (strands, vertices >= 1, 3)");
  if (dims[0] > std::numeric_limits<std::uint32_t>::max() / dims[1]) reader.Fail(header_at, "more than 2^32 vertices");
  const std::uint64_t values = dims[0] * dims[1] * 3;
  reader.RequireElements(values, scalar, "array values");

  HairModel model;
  model.points.resize(values);
  if (scalar == 4) {
    reader.ReadArray(model.points.data(), values, "float32 coordinates", true);
  } else {
    for (std::uint64_t i = 0; i < values; ++i) model.points[i] = static_cast<float>(reader.ReadFiniteFloat64("float64 coordinate"));
  }
  model.strand_offsets.resize(dims[0] + 1);
  for (std::uint64_t s = 0; s < dims[0]; ++s) model.strand_offsets[s + 1] = static_cast<std::uint32_t>((s + 1) * dims[1]);
  return model;
}

}  // namespace hair
