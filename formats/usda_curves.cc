// USD ASCII (.usda) BasisCurves. The writer emits one linear BasisCurves prim with
// curveVertexCounts, points, and, when the model has them, per-vertex widths and
// primvars:displayColor. The reader accepts that subset from any writer: every BasisCurves prim
// in the file (concatenated), its curveVertexCounts and points, and vertex-interpolated widths
// and displayColor; other prims, attributes and metadata are skipped. Transforms (xformOp) are
// not applied.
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

class UsdaScanner {
 public:
  UsdaScanner(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  bool AtEnd() {
    SkipSpaceAndComments();
    return pos_ >= text_.size();
  }
  char Peek() {
    SkipSpaceAndComments();
    return pos_ < text_.size() ? text_[pos_] : '\0';
  }
  void Expect(char c) {
    if (Peek() != c) Fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  /// Steps over one character (punctuation between the things the reader looks for).
  void SkipChar() {
    SkipSpaceAndComments();
    if (pos_ < text_.size()) ++pos_;
  }
  static bool IsWordChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '.' || c == '[' || c == ']';
  }
  bool Accept(char c) {
    if (Peek() != c) return false;
    ++pos_;
    return true;
  }
  /// An identifier-like token: letters, digits, '_', ':', '.', '[', ']'.
  std::string_view Word() {
    SkipSpaceAndComments();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && IsWordChar(text_[pos_])) ++pos_;
    if (pos_ == start) Fail("expected a name");
    return text_.substr(start, pos_ - start);
  }
  double Number() {
    SkipSpaceAndComments();
    double value = 0;
    const auto result = std::from_chars(text_.data() + pos_, text_.data() + text_.size(), value);
    if (result.ec != std::errc()) Fail("expected a number");
    if (!IsFiniteAsFloat32(value)) Fail("a value is not a finite float32 number");
    pos_ = static_cast<std::size_t>(result.ptr - text_.data());
    return value;
  }
  /// Skips one value of any shape: a string, a bracketed/parenthesised group, or a bare token.
  void SkipValue() {
    const char c = Peek();
    if (c == '"' || c == '\'') {
      SkipString();
    } else if (c == '[' || c == '(' || c == '{') {
      SkipGroup();
    } else {
      const std::size_t start = pos_;
      while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_])) && text_[pos_] != ')' &&
             text_[pos_] != ']' && text_[pos_] != '}' && text_[pos_] != ',') {
        ++pos_;
      }
      if (pos_ == start) Fail("expected a value");
    }
  }
  void SkipString() {
    const char quote = text_[pos_];
    const bool triple = text_.substr(pos_, 3) == std::string(3, quote);
    pos_ += triple ? 3 : 1;
    while (pos_ < text_.size()) {
      if (text_[pos_] == '\\') {
        pos_ += 2;
        continue;
      }
      if (triple ? text_.substr(pos_, 3) == std::string(3, quote) : text_[pos_] == quote) {
        pos_ += triple ? 3 : 1;
        return;
      }
      ++pos_;
    }
    Fail("a string is not closed");
  }
  /// Skips a balanced (...), [...] or {...} group, strings included.
  void SkipGroup() {
    int depth = 0;
    const std::size_t start = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '"' || c == '\'') {
        SkipString();
        continue;
      }
      if (c == '#') {
        SkipSpaceAndComments();
        continue;
      }
      if (c == '(' || c == '[' || c == '{') ++depth;
      if (c == ')' || c == ']' || c == '}') --depth;
      ++pos_;
      if (depth == 0) return;
    }
    pos_ = start;
    Fail("a bracket is not closed");
  }
  std::uint64_t line() const {
    std::uint64_t line = 1;
    for (std::size_t i = 0; i < pos_ && i < text_.size(); ++i) line += text_[i] == '\n';
    return line;
  }
  [[noreturn]] void Fail(const std::string& what) const { ThrowFormatErrorAtLine(name_, line(), what); }
  std::size_t remaining() const { return text_.size() - std::min(pos_, text_.size()); }

 private:
  void SkipSpaceAndComments() {
    while (pos_ < text_.size()) {
      if (std::isspace(static_cast<unsigned char>(text_[pos_]))) {
        ++pos_;
      } else if (text_[pos_] == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }

  std::string_view text_;
  std::string name_;
  std::size_t pos_ = 0;
};

// [a, b, c] of numbers, or [(x, y, z), ...] of `tuple`-sized tuples (tuple 0 = plain numbers).
std::vector<double> ParseNumberArray(UsdaScanner& scanner, int tuple) {
  std::vector<double> values;
  scanner.Expect('[');
  if (scanner.Accept(']')) return values;
  while (true) {
    if (tuple == 0) {
      values.push_back(scanner.Number());
    } else {
      scanner.Expect('(');
      for (int k = 0; k < tuple; ++k) {
        if (k > 0) scanner.Expect(',');
        values.push_back(scanner.Number());
      }
      scanner.Expect(')');
    }
    if (scanner.Accept(']')) return values;
    scanner.Expect(',');
  }
}

struct CurvesPrim {
  std::vector<double> counts, points, widths, colors;
  std::string widths_interpolation = "vertex", color_interpolation = "constant";
};

// The attribute's metadata block "( interpolation = "vertex" ... )": returns the interpolation.
std::string ParseAttributeMetadata(UsdaScanner& scanner, std::string fallback) {
  if (scanner.Peek() != '(') return fallback;
  scanner.Expect('(');
  while (!scanner.Accept(')')) {
    const std::string_view key = scanner.Word();
    scanner.Expect('=');
    if (key == "interpolation" && scanner.Peek() == '"') {
      // Read the quoted token.
      scanner.Expect('"');
      std::string value(scanner.Word());
      scanner.Expect('"');
      fallback = value;
    } else {
      scanner.SkipValue();
    }
    scanner.Accept(';');
  }
  return fallback;
}

void ParseCurvesBody(UsdaScanner& scanner, CurvesPrim& prim) {
  scanner.Expect('{');
  while (!scanner.Accept('}')) {
    if (scanner.AtEnd()) scanner.Fail("a BasisCurves prim is not closed with '}'");
    std::string_view word = scanner.Word();
    if (word == "def" || word == "over" || word == "class") {
      // A nested prim: skip its type, name, metadata and body.
      while (scanner.Peek() != '{') {
        if (scanner.AtEnd()) scanner.Fail("a nested prim has no body");
        scanner.SkipValue();
      }
      scanner.SkipGroup();
      continue;
    }
    if (word == "uniform" || word == "custom" || word == "varying") word = scanner.Word();
    const std::string_view type = word;
    const std::string_view attribute = scanner.Word();
    if (!scanner.Accept('=')) {
      ParseAttributeMetadata(scanner, "");
      continue;
    }
    if (attribute == "curveVertexCounts" && type == "int[]") {
      prim.counts = ParseNumberArray(scanner, 0);
    } else if (attribute == "points" && (type == "point3f[]" || type == "float3[]" || type == "point3d[]")) {
      prim.points = ParseNumberArray(scanner, 3);
    } else if (attribute == "widths" && type == "float[]") {
      prim.widths = ParseNumberArray(scanner, 0);
      prim.widths_interpolation = ParseAttributeMetadata(scanner, "vertex");
      continue;
    } else if (attribute == "primvars:displayColor" && type == "color3f[]") {
      prim.colors = ParseNumberArray(scanner, 3);
      prim.color_interpolation = ParseAttributeMetadata(scanner, "constant");
      continue;
    } else {
      scanner.SkipValue();
    }
    ParseAttributeMetadata(scanner, "");
  }
}

}  // namespace

HairModel ReadUsdaCurves(std::span<const std::uint8_t> bytes, const std::string& name) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.substr(0, 5) != "#usda") ThrowFormatErrorAtLine(name, 1, "expected the header \"#usda 1.0\"");
  UsdaScanner scanner(text.substr(text.find('\n') == std::string_view::npos ? text.size() : text.find('\n')), name);
  HairModel model;
  bool found = false;
  bool all_widths = true, all_colors = true;
  std::vector<float> widths, colors;
  while (!scanner.AtEnd()) {
    const char c = scanner.Peek();
    if (c == '(' || c == '[' || c == '{' || c == '"' || c == '\'') {
      scanner.SkipValue();
      continue;
    }
    if (!UsdaScanner::IsWordChar(c)) {
      scanner.SkipChar();
      continue;
    }
    const std::string_view word = scanner.Word();
    if (word != "def") continue;
    const std::string_view type = scanner.Peek() == '"' ? std::string_view() : scanner.Word();
    if (scanner.Peek() == '"') scanner.SkipValue();  // The prim name.
    if (scanner.Peek() == '(') scanner.SkipGroup();   // Prim metadata.
    if (type != "BasisCurves") {
      if (scanner.Peek() == '{') {
        // Look inside Xforms and Scopes for curves: step into the body instead of skipping it.
        scanner.Expect('{');
      }
      continue;
    }
    CurvesPrim prim;
    ParseCurvesBody(scanner, prim);
    found = true;
    std::uint64_t total = 0;
    for (double count : prim.counts) {
      if (!(count >= 1) || count != std::floor(count) || count > std::numeric_limits<std::uint32_t>::max()) {
        scanner.Fail("curveVertexCounts holds " + std::to_string(count) + "; expected positive integers");
      }
      total += static_cast<std::uint64_t>(count);
    }
    if (total * 3 != prim.points.size()) {
      scanner.Fail("curveVertexCounts add up to " + std::to_string(total) + " vertices but points has " +
                   std::to_string(prim.points.size() / 3));
    }
    if (model.num_points() + total > std::numeric_limits<std::uint32_t>::max()) scanner.Fail("more than 2^32 vertices");
    for (double count : prim.counts) model.strand_offsets.push_back(model.strand_offsets.back() + static_cast<std::uint32_t>(count));
    for (double p : prim.points) model.points.push_back(static_cast<float>(p));
    const bool vertex_widths = prim.widths.size() == total && (prim.widths_interpolation == "vertex" || prim.widths_interpolation == "varying");
    const bool vertex_colors = prim.colors.size() == 3 * total && (prim.color_interpolation == "vertex" || prim.color_interpolation == "varying");
    all_widths = all_widths && vertex_widths;
    all_colors = all_colors && vertex_colors;
    if (vertex_widths) for (double w : prim.widths) {
      if (w < 0) scanner.Fail("a width is negative");
      widths.push_back(static_cast<float>(w));
    }
    if (vertex_colors) for (double c2 : prim.colors) colors.push_back(static_cast<float>(c2));
  }
  if (!found) ThrowFormatErrorAtLine(name, scanner.line(), "the file has no BasisCurves prim");
  if (all_widths) model.thickness = std::move(widths);
  if (all_colors) model.colors = std::move(colors);
  return model;
}

std::string WriteUsdaCurves(const HairModel& model) {
  std::string out;
  out.reserve(model.num_points() * (model.has_colors() ? 80 : 40) + 1024);
  out += "#usda 1.0\n(\n    defaultPrim = \"hair\"\n    metersPerUnit = 1\n    upAxis = \"Y\"\n    doc = \"hair-toolkit strands\"\n)\n\n";
  out += "def BasisCurves \"hair\"\n{\n    uniform token type = \"linear\"\n    uniform token wrap = \"nonperiodic\"\n";
  out += "    int[] curveVertexCounts = [";
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    if (s) out += ", ";
    AppendUnsigned(out, model.strand_size(s));
  }
  out += "]\n    point3f[] points = [";
  for (std::size_t v = 0; v < model.num_points(); ++v) {
    if (v) out += ", ";
    AppendTuple3(out, model.point(v));
  }
  out += "]\n";
  if (model.has_thickness()) {
    out += "    float[] widths = [";
    for (std::size_t v = 0; v < model.num_points(); ++v) {
      if (v) out += ", ";
      AppendFloat(out, model.thickness[v]);
    }
    out += "] (\n        interpolation = \"vertex\"\n    )\n";
  }
  if (model.has_colors()) {
    out += "    color3f[] primvars:displayColor = [";
    for (std::size_t v = 0; v < model.num_points(); ++v) {
      if (v) out += ", ";
      AppendTuple3(out, model.colors.data() + 3 * v);
    }
    out += "] (\n        interpolation = \"vertex\"\n    )\n";
  }
  out += "}\n";
  return out;
}

}  // namespace hair
