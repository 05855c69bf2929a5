// The hair model in memory: structure of arrays, no per-strand heap allocation.
//
// Strands are polylines ordered root first. A strand of one vertex means "no hair at this root"
// (as in USC-HairSalon, where every style has one strand per scalp root). Units are those of the
// source file; the canonical head frame is metres, y up, face towards +z (../shared/DESIGN.md).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/vec3.h"

namespace hair {

struct HairModel {
  /// #P by 3 vertex positions, xyz interleaved, float32.
  std::vector<float> points;
  /// #S + 1 offsets into the vertices (not into `points`' floats): strand s is the vertices
  /// [strand_offsets[s], strand_offsets[s + 1]). Always starts with 0 when the model has strands.
  std::vector<std::uint32_t> strand_offsets{0};
  /// Empty, or #P by 3 linear RGB colour in [0, 1].
  std::vector<float> colors;
  /// Empty, or #P strand widths (diameters), in the model's length unit.
  std::vector<float> thickness;
  /// Empty, or #P opacity complements in [0, 1] (Cem Yuksel's .hair "transparency").
  std::vector<float> transparency;

  /// File-wide values of attributes that have no per-vertex array, where a format carries them
  /// (Cem Yuksel's .hair header). Kept so that .hair -> .hair is lossless; writers of formats
  /// without such a notion ignore them rather than inventing per-vertex data from them (tools
  /// often write 1.0 as a default thickness whatever the unit).
  struct Defaults {
    float thickness = 1.0f;
    float transparency = 0.0f;
    std::array<float, 3> color{1.0f, 1.0f, 1.0f};
  };
  Defaults defaults;

  std::size_t num_strands() const { return strand_offsets.empty() ? 0 : strand_offsets.size() - 1; }
  std::size_t num_points() const { return points.size() / 3; }
  std::uint32_t strand_begin(std::size_t s) const { return strand_offsets[s]; }
  std::uint32_t strand_size(std::size_t s) const { return strand_offsets[s + 1] - strand_offsets[s]; }
  const float* point(std::size_t v) const { return points.data() + 3 * v; }

  bool has_colors() const { return !colors.empty(); }
  bool has_thickness() const { return !thickness.empty(); }
  bool has_transparency() const { return !transparency.empty(); }

  /// Appends a strand of `count` vertices (xyz interleaved). Optional attributes must be given
  /// for every strand or for none.
  void AddStrand(std::span<const float> xyz);

  /// Reserves room for the given totals (a reader that knows them up front avoids regrowth).
  void Reserve(std::size_t strands, std::size_t points);

  /// Checks the invariants (offsets monotone and matching the point count, attribute array
  /// sizes, finite values, colours in range). Throws ValueError naming `source_name`.
  void Validate(const std::string& source_name) const;

  /// Multiplies positions and thickness by `factor` (unit conversion).
  void Scale(float factor);
};

struct BoundingBox {
  std::array<float, 3> min{0, 0, 0};
  std::array<float, 3> max{0, 0, 0};
  bool empty = true;
};

BoundingBox ComputeBoundingBox(const HairModel& model);

/// Polyline length of strand s, in the model's unit.
double StrandLength(const HairModel& model, std::size_t s);

/// The position of vertex v (not of a strand's v-th).
inline Vec3 VertexPosition(const HairModel& model, std::size_t v) { return {model.points[3 * v], model.points[3 * v + 1], model.points[3 * v + 2]}; }

/// Summary statistics for `hairindex stats`.
struct HairStats {
  std::size_t num_strands = 0;
  std::size_t num_points = 0;
  std::size_t num_single_vertex_strands = 0;  // "No hair at this root" placeholders.
  BoundingBox bounds;
  double length_min = 0, length_max = 0, length_mean = 0, length_median = 0, length_total = 0;
  std::uint32_t points_min = 0, points_max = 0;
  double points_mean = 0;
  bool has_colors = false, has_thickness = false, has_transparency = false;
};

/// Lengths and point counts are taken over strands of two or more vertices.
HairStats ComputeHairStats(const HairModel& model);

/// True when both models have the same strands and positions within `tolerance` (absolute, per
/// coordinate). Attributes are not compared.
bool SameGeometry(const HairModel& a, const HairModel& b, float tolerance, std::string* why = nullptr);

}  // namespace hair
