#include "indexer/convert.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {

void ConvertOptions::Check() const {
  if (input.empty()) throw ValueError("convert: an input file is required");
  if (output.empty()) throw ValueError("convert: an output file is required");
  if (!std::isfinite(scale) || scale <= 0) throw ValueError("convert: --scale must be a positive finite number, got " + std::to_string(scale));
  const StrandFormat format = output_format ? *output_format : StrandFormatFromExtension(output);
  if (!CanWriteStrandFormat(format)) {
    throw ValueError("convert: " + output.string() + ": ." + std::string(StrandFormatName(format)) +
                     " is read-only here; write .data, .hair, .ply, .obj or .usda");
  }
}

ConvertSummary ConvertStrandFile(const ConvertOptions& options) {
  options.Check();
  ConvertSummary summary;
  const auto bytes = ReadFileBytes(options.input);
  summary.input_format = DetectStrandFormat(bytes, options.input.string());
  HairModel model = ReadStrands(bytes, summary.input_format, options.input.string());
  if (options.scale != 1.0f) model.Scale(options.scale);
  summary.output_format = options.output_format ? *options.output_format : StrandFormatFromExtension(options.output);
  WriteHairModel(model, options.output, summary.output_format);
  summary.num_strands = model.num_strands();
  summary.num_points = model.num_points();
  return summary;
}

std::string FormatHairStats(const HairStats& stats, const std::string& source, std::string_view format_name, bool json) {
  if (json) {
    nlohmann::json out{
        {"file", source},
        {"format", format_name},
        {"strands", stats.num_strands},
        {"points", stats.num_points},
        {"single_vertex_strands", stats.num_single_vertex_strands},
        {"bounding_box", {{"min", stats.bounds.min}, {"max", stats.bounds.max}}},
        {"strand_length", {{"min", stats.length_min}, {"max", stats.length_max}, {"mean", stats.length_mean},
                           {"median", stats.length_median}, {"total", stats.length_total}}},
        {"points_per_strand", {{"min", stats.points_min}, {"max", stats.points_max}, {"mean", stats.points_mean}}},
        {"attributes", {{"color", stats.has_colors}, {"thickness", stats.has_thickness}, {"transparency", stats.has_transparency}}},
    };
    return out.dump(2) + "\n";
  }
  char buffer[2048];
  const auto& b = stats.bounds;
  std::snprintf(buffer, sizeof(buffer),
                "file              %s\n"
                "format            %.*s\n"
                "strands           %zu (%zu single-vertex placeholders)\n"
                "points            %zu\n"
                "bounding box      [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]\n"
                "size              %.6g x %.6g x %.6g\n"
                "strand length     min %.6g  median %.6g  mean %.6g  max %.6g  total %.6g\n"
                "points per strand min %u  mean %.2f  max %u\n"
                "attributes        colour %s, thickness %s, transparency %s\n",
                source.c_str(), int(format_name.size()), format_name.data(), stats.num_strands, stats.num_single_vertex_strands,
                stats.num_points, b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2], b.max[0] - b.min[0],
                b.max[1] - b.min[1], b.max[2] - b.min[2], stats.length_min, stats.length_median, stats.length_mean,
                stats.length_max, stats.length_total, stats.points_min, stats.points_mean, stats.points_max,
                stats.has_colors ? "yes" : "no", stats.has_thickness ? "yes" : "no", stats.has_transparency ? "yes" : "no");
  return buffer;
}

}  // namespace hair
