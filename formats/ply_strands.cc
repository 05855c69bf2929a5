// PLY strands: an ascii or binary (little/big endian) PLY whose "vertex" element holds x, y, z
// (optionally red/green/blue, thickness) and whose strands come from either
//   - a "strand" element with "nsegs" (strand i is the next nsegs + 1 vertices), as CT2Hair and
//     hairutil write it, or with a list property "vertex_indices"; or
//   - an "edge" element of vertex1/vertex2 pairs, chained into polylines.
// Any other element or property is parsed and skipped.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>

#include "formats/byte_reader.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> ParsePlyType(std::string_view name) {
  if (name == "char" || name == "int8") return PlyType::kInt8;
  if (name == "uchar" || name == "uint8") return PlyType::kUint8;
  if (name == "short" || name == "int16") return PlyType::kInt16;
  if (name == "ushort" || name == "uint16") return PlyType::kUint16;
  if (name == "int" || name == "int32") return PlyType::kInt32;
  if (name == "uint" || name == "uint32") return PlyType::kUint32;
  if (name == "float" || name == "float32") return PlyType::kFloat32;
  if (name == "double" || name == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::size_t PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool IsIntegral(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  int Find(std::string_view property) const {
    for (std::size_t i = 0; i < properties.size(); ++i) {
      if (properties[i].name == property) return static_cast<int>(i);
    }
    return -1;
  }
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
};

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

PlyHeader ParseHeader(std::span<const std::uint8_t> bytes, const std::string& name) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  PlyHeader header;
  std::size_t pos = 0;
  std::uint64_t line_number = 0;
  bool saw_format = false;
  auto fail = [&](const std::string& what) { ThrowFormatErrorAtLine(name, line_number, what); };
  while (true) {
    ++line_number;
    const std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) fail("the header has no \"end_header\" line");
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    const auto words = SplitWords(line);
    if (line_number == 1) {
      if (words.size() != 1 || words[0] != "ply") fail("expected the magic line \"ply\"");
      continue;
    }
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "end_header") break;
    if (words[0] == "format") {
      if (words.size() != 3) fail("expected \"format <encoding> 1.0\"");
      if (words[1] == "ascii") header.encoding = PlyEncoding::kAscii;
      else if (words[1] == "binary_little_endian") header.encoding = PlyEncoding::kBinaryLittle;
      else if (words[1] == "binary_big_endian") header.encoding = PlyEncoding::kBinaryBig;
      else fail("unknown encoding \"" + std::string(words[1]) + "\"; expected ascii, binary_little_endian or binary_big_endian");
      saw_format = true;
    } else if (words[0] == "element") {
      if (words.size() != 3) fail("expected \"element <name> <count>\"");
      PlyElement element;
      element.name = std::string(words[1]);
      const auto [ptr, ec] = std::from_chars(words[2].data(), words[2].data() + words[2].size(), element.count);
      if (ec != std::errc() || ptr != words[2].data() + words[2].size()) fail("element count \"" + std::string(words[2]) + "\" is not a non-negative integer");
      header.elements.push_back(std::move(element));
    } else if (words[0] == "property") {
      if (header.elements.empty()) fail("a property comes before any element");
      PlyProperty property;
      if (words.size() == 5 && words[1] == "list") {
        const auto count_type = ParsePlyType(words[2]);
        const auto item_type = ParsePlyType(words[3]);
        if (!count_type || !item_type || !IsIntegral(*count_type)) fail("bad list property types");
        property.is_list = true;
        property.count_type = *count_type;
        property.type = *item_type;
        property.name = std::string(words[4]);
      } else if (words.size() == 3) {
        const auto type = ParsePlyType(words[1]);
        if (!type) fail("unknown property type \"" + std::string(words[1]) + "\"");
        property.type = *type;
        property.name = std::string(words[2]);
      } else {
        fail("expected \"property <type> <name>\" or \"property list <count type> <type> <name>\"");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      fail("unexpected header keyword \"" + std::string(words[0]) + "\"");
    }
  }
  if (!saw_format) ThrowFormatErrorAtLine(name, 2, "expected a \"format\" line");
  header.body_offset = pos;
  return header;
}

// Reads values one at a time from either encoding; reports byte offsets (binary) or the
// record number (ascii).
class PlyValueSource {
 public:
  PlyValueSource(std::span<const std::uint8_t> bytes, const PlyHeader& header, const std::string& name)
      : encoding_(header.encoding), reader_(bytes, name), name_(name) {
    reader_.Seek(header.body_offset, "body");
    reader_.set_big_endian(encoding_ == PlyEncoding::kBinaryBig);
    text_ = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    pos_ = header.body_offset;
  }

  double Next(PlyType type, const char* what) {
    if (encoding_ == PlyEncoding::kAscii) return NextAscii(type, what);
    switch (type) {
      case PlyType::kInt8: return reader_.Read<std::int8_t>(what);
      case PlyType::kUint8: return reader_.Read<std::uint8_t>(what);
      case PlyType::kInt16: return reader_.Read<std::int16_t>(what);
      case PlyType::kUint16: return reader_.Read<std::uint16_t>(what);
      case PlyType::kInt32: return reader_.Read<std::int32_t>(what);
      case PlyType::kUint32: return reader_.Read<std::uint32_t>(what);
      case PlyType::kFloat32: return reader_.Read<float>(what);
      case PlyType::kFloat64: return reader_.Read<double>(what);
    }
    return 0;
  }

  /// Before allocating `count` records of at least `min_record_bytes` each.
  /// `values_per_record` sizes ascii records: a value takes at least two characters there (a
  /// digit and a separator).
  void RequireRecords(std::uint64_t count, std::uint64_t min_record_bytes, std::uint64_t values_per_record, const char* what) {
    const std::uint64_t per = encoding_ == PlyEncoding::kAscii ? 2 * values_per_record : min_record_bytes;
    const std::size_t left = encoding_ == PlyEncoding::kAscii ? text_.size() - std::min(pos_, text_.size()) : reader_.remaining();
    if (per != 0 && count > left / per) {
      Fail("the header announces " + std::to_string(count) + " " + what + ", more than the " + std::to_string(left) +
           " bytes left can hold");
    }
  }

  std::size_t offset() const { return encoding_ == PlyEncoding::kAscii ? pos_ : reader_.offset(); }

  [[noreturn]] void Fail(const std::string& what) const { ThrowFormatErrorAt(name_, offset(), what); }

 private:
  double NextAscii(PlyType type, const char* what) {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (pos_ >= text_.size()) Fail(std::string("expected ") + what + ", found the end of the file");
    const char* begin = text_.data() + pos_;
    const char* end = text_.data() + text_.size();
    double value = 0;
    std::from_chars_result result;
    if (IsIntegral(type)) {
      long long integer = 0;
      result = std::from_chars(begin, end, integer);
      value = static_cast<double>(integer);
    } else {
      result = std::from_chars(begin, end, value);
    }
    if (result.ec != std::errc() || (result.ptr < end && !std::isspace(static_cast<unsigned char>(*result.ptr)))) {
      Fail(std::string("expected ") + what + " as a " + (IsIntegral(type) ? "integer" : "number"));
    }
    pos_ = static_cast<std::size_t>(result.ptr - text_.data());
    return value;
  }

  PlyEncoding encoding_;
  ByteReader reader_;
  std::string name_;
  std::string_view text_;
  std::size_t pos_ = 0;
};

std::uint64_t CheckedIndex(PlyValueSource& source, double value, std::uint64_t limit, const char* what) {
  if (!(value >= 0) || value >= static_cast<double>(limit) || value != std::floor(value)) {
    source.Fail(std::string(what) + " " + std::to_string(value) + " is not a vertex index below " + std::to_string(limit));
  }
  return static_cast<std::uint64_t>(value);
}

}  // namespace

HairModel ReadPlyStrands(std::span<const std::uint8_t> bytes, const std::string& name) {
  const PlyHeader header = ParseHeader(bytes, name);
  PlyValueSource source(bytes, header, name);

  const PlyElement* vertex_element = nullptr;
  for (const auto& element : header.elements) {
    if (element.name == "vertex") vertex_element = &element;
  }
  if (!vertex_element) ThrowFormatErrorAt(name, header.body_offset, "expected a \"vertex\" element");
  const int px = vertex_element->Find("x"), py = vertex_element->Find("y"), pz = vertex_element->Find("z");
  if (px < 0 || py < 0 || pz < 0) ThrowFormatErrorAt(name, header.body_offset, "the vertex element needs x, y and z properties");
  const int pr = vertex_element->Find("red"), pg = vertex_element->Find("green"), pb = vertex_element->Find("blue");
  const bool has_color = pr >= 0 && pg >= 0 && pb >= 0;
  int pt = vertex_element->Find("thickness");
  if (pt < 0) pt = vertex_element->Find("width");
  const int pradius = vertex_element->Find("radius");

  std::vector<float> points, colors, thickness;
  std::vector<std::uint32_t> strand_sizes;                       // From a "strand" element.
  std::vector<std::vector<std::uint32_t>> strand_lists;           // From "vertex_indices" lists.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;     // From an "edge" element.
  bool have_strand_element = false;
  std::uint64_t num_vertices = 0;

  for (const auto& element : header.elements) {
    if (element.properties.empty() && element.count > 0) {
      source.Fail("element \"" + element.name + "\" has " + std::to_string(element.count) + " records but no properties");
    }
    std::uint64_t min_record = 0;
    for (const auto& property : element.properties) min_record += property.is_list ? PlyTypeSize(property.count_type) : PlyTypeSize(property.type);
    source.RequireRecords(element.count, min_record, element.properties.size(), (element.name + " records").c_str());
    std::vector<double> values(element.properties.size());
    const bool is_vertex = &element == vertex_element;
    const bool is_strand = element.name == "strand";
    const bool is_edge = element.name == "edge";
    const int nsegs = is_strand ? element.Find("nsegs") : -1;
    const int indices = is_strand ? element.Find("vertex_indices") : -1;
    const int v1 = is_edge ? element.Find("vertex1") : -1, v2 = is_edge ? element.Find("vertex2") : -1;
    if (is_vertex) {
      if (element.count > std::numeric_limits<std::uint32_t>::max()) source.Fail("more than 2^32 vertices");
      num_vertices = element.count;
      points.reserve(3 * element.count);
      if (has_color) colors.reserve(3 * element.count);
      if (pt >= 0 || pradius >= 0) thickness.reserve(element.count);
    }
    if (is_strand && (nsegs >= 0 || indices >= 0)) have_strand_element = true;
    for (std::uint64_t r = 0; r < element.count; ++r) {
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (!property.is_list) {
          values[p] = source.Next(property.type, property.name.c_str());
          continue;
        }
        const double count = source.Next(property.count_type, "list length");
        if (!(count >= 0)) source.Fail("list length " + std::to_string(count) + " is negative");
        const auto n = static_cast<std::uint64_t>(count);
        source.RequireRecords(n, PlyTypeSize(property.type), 1, "list items");
        if (static_cast<int>(p) == indices) {
          if (num_vertices == 0 && vertex_element->count != 0) source.Fail("strand lists must come after the vertex element");
          std::vector<std::uint32_t> list(n);
          for (std::uint64_t i = 0; i < n; ++i) {
            list[i] = static_cast<std::uint32_t>(CheckedIndex(source, source.Next(property.type, "vertex index"), vertex_element->count, "strand vertex index"));
          }
          if (list.empty()) source.Fail("strand " + std::to_string(r) + " lists no vertices");
          strand_lists.push_back(std::move(list));
        } else {
          for (std::uint64_t i = 0; i < n; ++i) source.Next(property.type, "list item");
        }
      }
      if (is_vertex) {
        const std::size_t at = source.offset();
        for (int axis : {px, py, pz}) {
          if (!IsFiniteAsFloat32(values[axis])) ThrowFormatErrorAt(name, at, "vertex " + std::to_string(r) + " has a non-finite coordinate");
          points.push_back(static_cast<float>(values[axis]));
        }
        if (has_color) {
          for (int channel : {pr, pg, pb}) {
            const PlyType type = element.properties[channel].type;
            double c = values[channel];
            if (type == PlyType::kUint8) c /= 255.0;
            else if (type == PlyType::kUint16) c /= 65535.0;
            if (!IsFiniteAsFloat32(c)) ThrowFormatErrorAt(name, at, "vertex " + std::to_string(r) + " has a non-finite colour");
            colors.push_back(static_cast<float>(c));
          }
        }
        if (pt >= 0 || pradius >= 0) {
          const double t = pt >= 0 ? values[pt] : 2.0 * values[pradius];
          if (!IsFiniteAsFloat32(t) || t < 0) ThrowFormatErrorAt(name, at, "vertex " + std::to_string(r) + " has a negative or non-finite thickness");
          thickness.push_back(static_cast<float>(t));
        }
      } else if (is_strand && nsegs >= 0) {
        const double segments = values[nsegs];
        if (!(segments >= 0) || segments > std::numeric_limits<std::uint32_t>::max() - 1.0) {
          source.Fail("strand " + std::to_string(r) + " has " + std::to_string(segments) + " segments; expected 0 or more");
        }
        strand_sizes.push_back(static_cast<std::uint32_t>(segments) + 1);
      } else if (is_edge && v1 >= 0 && v2 >= 0) {
        const auto a = CheckedIndex(source, values[v1], vertex_element->count, "edge vertex1");
        const auto b = CheckedIndex(source, values[v2], vertex_element->count, "edge vertex2");
        edges.emplace_back(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
      }
    }
  }

  HairModel model;
  auto copy_vertex = [&](std::uint32_t v) {
    model.points.insert(model.points.end(), points.begin() + 3 * v, points.begin() + 3 * v + 3);
    if (has_color) model.colors.insert(model.colors.end(), colors.begin() + 3 * v, colors.begin() + 3 * v + 3);
    if (!thickness.empty()) model.thickness.push_back(thickness[v]);
  };
  if (!strand_sizes.empty() || (have_strand_element && strand_lists.empty())) {
    // Consecutive vertices: strand i takes the next nsegs_i + 1 of them.
    std::uint64_t total = 0;
    model.strand_offsets.reserve(strand_sizes.size() + 1);
    for (std::uint32_t size : strand_sizes) {
      total += size;
      if (total > num_vertices) break;
      model.strand_offsets.push_back(static_cast<std::uint32_t>(total));
    }
    if (total != num_vertices) {
      ThrowFormatErrorAt(name, header.body_offset, "the strands' nsegs + 1 add up to " + std::to_string(total) +
                                                       " vertices but the vertex element has " + std::to_string(num_vertices));
    }
    model.points = std::move(points);
    model.colors = std::move(colors);
    model.thickness = std::move(thickness);
  } else if (!strand_lists.empty()) {
    for (const auto& list : strand_lists) {
      for (std::uint32_t v : list) copy_vertex(v);
      model.strand_offsets.push_back(static_cast<std::uint32_t>(model.num_points()));
    }
  } else if (!edges.empty()) {
    // Chain edges into polylines: a strand starts at a vertex with an outgoing edge and no
    // incoming one. Branching (two edges out of a vertex) is not a strand.
    constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> next(num_vertices, kNone);
    std::vector<std::uint8_t> has_incoming(num_vertices, 0);
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const auto [a, b] = edges[e];
      if (a == b || next[a] != kNone || has_incoming[b]) {
        ThrowFormatErrorAt(name, header.body_offset, "edge " + std::to_string(e) + " (" + std::to_string(a) + ", " + std::to_string(b) +
                                                         ") makes a vertex branch or loop; strands must be simple polylines");
      }
      next[a] = b;
      has_incoming[b] = 1;
    }
    std::uint64_t visited = 0;
    for (std::uint32_t v = 0; v < num_vertices; ++v) {
      if (has_incoming[v] || next[v] == kNone) continue;
      for (std::uint32_t u = v; u != kNone; u = next[u]) {
        copy_vertex(u);
        ++visited;
      }
      model.strand_offsets.push_back(static_cast<std::uint32_t>(model.num_points()));
    }
    if (visited < edges.size() + 1) {
      ThrowFormatErrorAt(name, header.body_offset, "the edges contain a closed loop; strands must be open polylines");
    }
  } else {
    ThrowFormatErrorAt(name, header.body_offset, "expected a \"strand\" element (nsegs or vertex_indices) or an \"edge\" element (vertex1, vertex2)");
  }
  return model;
}

std::string WritePlyStrands(const HairModel& model) {
  std::uint32_t max_segments = 0;
  for (std::size_t s = 0; s < model.num_strands(); ++s) max_segments = std::max(max_segments, model.strand_size(s) - 1);
  const bool short_counts = max_segments <= std::numeric_limits<std::uint16_t>::max();
  const std::size_t num_edges = model.num_points() - model.num_strands();
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment hair-toolkit strands\n";
  header += "element vertex " + std::to_string(model.num_points()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (model.has_colors()) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (model.has_thickness()) header += "property float thickness\n";
  header += "element strand " + std::to_string(model.num_strands()) + "\nproperty " + (short_counts ? "ushort" : "uint") + " nsegs\n";
  header += "element edge " + std::to_string(num_edges) + "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  if (model.num_points() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) throw ValueError("PLY edges index at most 2^31-1 vertices");

  ByteWriter writer;
  writer.Reserve(header.size() + model.num_points() * 24 + model.num_strands() * 4);
  writer.WriteBytes(header.data(), header.size());
  for (std::size_t v = 0; v < model.num_points(); ++v) {
    writer.WriteArray(model.point(v), 3);
    if (model.has_colors()) {
      for (int c = 0; c < 3; ++c) {
        const float value = std::clamp(model.colors[3 * v + c], 0.0f, 1.0f);
        writer.Write<std::uint8_t>(static_cast<std::uint8_t>(std::lround(value * 255.0f)));
      }
    }
    if (model.has_thickness()) writer.Write<float>(model.thickness[v]);
  }
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    if (short_counts) writer.Write<std::uint16_t>(static_cast<std::uint16_t>(model.strand_size(s) - 1));
    else writer.Write<std::uint32_t>(model.strand_size(s) - 1);
  }
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    for (std::uint32_t v = model.strand_begin(s) + 1; v < model.strand_offsets[s + 1]; ++v) {
      writer.Write<std::int32_t>(static_cast<std::int32_t>(v - 1));
      writer.Write<std::int32_t>(static_cast<std::int32_t>(v));
    }
  }
  return std::move(writer.bytes());
}

}  // namespace hair
