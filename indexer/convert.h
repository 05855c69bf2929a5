// `hairindex convert` and `hairindex stats`: strand files in, strand files or summaries out.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "formats/hair_model.h"
#include "formats/strand_formats.h"

namespace hair {

struct ConvertOptions {
  /// Any readable strand file; its format is detected by content.
  std::filesystem::path input;
  /// Output file; its extension chooses the format unless `output_format` is set.
  std::filesystem::path output;
  /// Multiplies positions and thickness (for example 0.001 for millimetres to metres).
  float scale = 1.0f;
  /// Overrides the format implied by the output's extension.
  std::optional<StrandFormat> output_format;

  /// Throws ValueError for a missing path, a non-positive or non-finite scale, or an output
  /// format that cannot be written.
  void Check() const;
};

struct ConvertSummary {
  StrandFormat input_format = StrandFormat::kUscData;
  StrandFormat output_format = StrandFormat::kUscData;
  std::size_t num_strands = 0, num_points = 0;
};

/// Reads, scales and writes atomically (no partial output on failure).
ConvertSummary ConvertStrandFile(const ConvertOptions& options);

/// Human-readable or JSON summary of a model (the output of `hairindex stats`).
std::string FormatHairStats(const HairStats& stats, const std::string& source, std::string_view format_name, bool json);

}  // namespace hair
