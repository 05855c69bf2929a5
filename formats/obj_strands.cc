// OBJ polylines: "v x y z [r g b]" vertices and "l i j k ..." lines (1-based; negative indices
// count back from the last vertex; "i/t" takes i). A line that starts where the previous one
// ended continues the same strand, so exporters that write one segment per "l" read as strands.
// Faces, normals, groups and materials are ignored.
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>

#include "base/errors.h"
#include "formats/byte_reader.h"
#include "formats/strand_formats.h"
#include "formats/text_numbers.h"

namespace hair {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view NextWord(std::string_view line, std::size_t& pos) {
  while (pos < line.size() && IsBlank(line[pos])) ++pos;
  const std::size_t start = pos;
  while (pos < line.size() && !IsBlank(line[pos])) ++pos;
  return line.substr(start, pos - start);
}

}  // namespace

HairModel ReadObjStrands(std::span<const std::uint8_t> bytes, const std::string& name) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::vector<float> vertices, vertex_colors;
  bool colors_everywhere = true;
  HairModel model;
  std::int64_t previous_last = -1;  // Vertex index that ended the previous "l" line.
  std::uint64_t line_number = 0;
  std::size_t pos = 0;
  std::vector<std::uint32_t> indices;
  // Colours are resolved after the file is read: we only know then whether every vertex has one.
  std::vector<std::uint32_t> strand_vertex_ids;

  while (pos < text.size()) {
    ++line_number;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    std::size_t at = 0;
    const std::string_view keyword = NextWord(line, at);
    if (keyword == "v") {
      double values[6];
      int count = 0;
      for (std::string_view word = NextWord(line, at); !word.empty(); word = NextWord(line, at)) {
        if (count == 6) ThrowFormatErrorAtLine(name, line_number, "a vertex has more than 6 values (x y z r g b)");
        const auto result = std::from_chars(word.data(), word.data() + word.size(), values[count]);
        if (result.ec != std::errc() || result.ptr != word.data() + word.size() || !IsFiniteAsFloat32(values[count])) {
          ThrowFormatErrorAtLine(name, line_number, "vertex value \"" + std::string(word) + "\" is not a finite number");
        }
        ++count;
      }
      if (count < 3) ThrowFormatErrorAtLine(name, line_number, "a vertex needs x, y and z");
      if (vertices.size() / 3 >= std::numeric_limits<std::uint32_t>::max()) ThrowFormatErrorAtLine(name, line_number, "more than 2^32 vertices");
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(values[k]));
      if (count == 6) {
        for (int k = 3; k < 6; ++k) vertex_colors.push_back(static_cast<float>(values[k]));
      } else {
        colors_everywhere = false;
        vertex_colors.insert(vertex_colors.end(), 3, 0.0f);
      }
    } else if (keyword == "l") {
      indices.clear();
      const std::int64_t num_vertices = static_cast<std::int64_t>(vertices.size() / 3);
      for (std::string_view word = NextWord(line, at); !word.empty(); word = NextWord(line, at)) {
        const std::string_view index_text = word.substr(0, word.find('/'));
        std::int64_t index = 0;
        const auto result = std::from_chars(index_text.data(), index_text.data() + index_text.size(), index);
        if (result.ec != std::errc() || result.ptr != index_text.data() + index_text.size() || index == 0) {
          ThrowFormatErrorAtLine(name, line_number, "polyline index \"" + std::string(word) + "\" is not a non-zero integer");
        }
        const std::int64_t resolved = index > 0 ? index - 1 : num_vertices + index;
        if (resolved < 0 || resolved >= num_vertices) {
          ThrowFormatErrorAtLine(name, line_number, "polyline index " + std::to_string(index) + " refers to a vertex that is not defined (" +
                                                        std::to_string(num_vertices) + " so far)");
        }
        indices.push_back(static_cast<std::uint32_t>(resolved));
      }
      if (indices.empty()) ThrowFormatErrorAtLine(name, line_number, "a polyline needs at least one vertex index");
      std::size_t first = 0;
      if (previous_last >= 0 && indices.size() >= 2 && indices[0] == previous_last) {
        first = 1;  // Continues the previous strand.
      } else {
        if (model.num_points() > 0 || !strand_vertex_ids.empty()) model.strand_offsets.push_back(static_cast<std::uint32_t>(strand_vertex_ids.size()));
      }
      for (std::size_t i = first; i < indices.size(); ++i) strand_vertex_ids.push_back(indices[i]);
      previous_last = indices.back();
    } else {
      previous_last = -1;  // Anything else between two "l" lines ends the strand.
    }
  }
  if (strand_vertex_ids.empty()) ThrowFormatErrorAtLine(name, line_number, "the file has no polylines (\"l\" lines)");
  model.strand_offsets.push_back(static_cast<std::uint32_t>(strand_vertex_ids.size()));
  model.points.reserve(strand_vertex_ids.size() * 3);
  for (std::uint32_t v : strand_vertex_ids) model.points.insert(model.points.end(), vertices.begin() + 3 * v, vertices.begin() + 3 * v + 3);
  if (colors_everywhere && !vertex_colors.empty()) {
    model.colors.reserve(strand_vertex_ids.size() * 3);
    for (std::uint32_t v : strand_vertex_ids) model.colors.insert(model.colors.end(), vertex_colors.begin() + 3 * v, vertex_colors.begin() + 3 * v + 3);
  }
  return model;
}

std::string WriteObjStrands(const HairModel& model) {
  std::string out;
  out.reserve(model.num_points() * (model.has_colors() ? 64 : 40) + model.num_strands() * 16);
  out += "# hair-toolkit strands: ";
  AppendUnsigned(out, model.num_strands());
  out += " polylines\n";
  for (std::size_t v = 0; v < model.num_points(); ++v) {
    const float* p = model.point(v);
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      AppendFloat(out, p[k]);
    }
    if (model.has_colors()) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendFloat(out, model.colors[3 * v + k]);
      }
    }
    out += '\n';
  }
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    out += 'l';
    for (std::uint32_t v = model.strand_begin(s); v < model.strand_offsets[s + 1]; ++v) {
      out += ' ';
      AppendUnsigned(out, v + 1);
    }
    out += '\n';
  }
  return out;
}

}  // namespace hair
