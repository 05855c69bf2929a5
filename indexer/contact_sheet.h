// A contact sheet: a grid of thumbnails of hairstyles on the head, for people to look at a
// database. A small z-buffered rasteriser (triangles for the head, lines for the strands),
// supersampled twice; the full renderer is `hairrecon render`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "formats/hair_model.h"
#include "formats/mesh.h"

namespace hair {

struct ContactSheetOptions {
  /// Thumbnails per row and per column.
  int grid = 6;
  /// Thumbnail size, pixels.
  int thumbnail = 160;
  /// View direction: yaw about the vertical axis from the front, degrees.
  double yaw_degrees = 25.0;
  /// At most this many strands are drawn per style (evenly spaced), to keep thumbnails legible.
  int max_strands = 4000;

  void Check() const;
};

/// One thumbnail per style, row by row; captions are drawn under each. Returns PNG bytes.
std::string RenderContactSheetPng(const TriangleMesh& head, const std::vector<HairModel>& styles,
                                  const std::vector<std::string>& captions, const ContactSheetOptions& options);

/// Renders grid x grid styles of a `hairindex synth` database (evenly spaced over its ids) into
/// `png`, atomically. Throws IoError / FormatError naming the file.
void WriteDatabaseContactSheet(const std::filesystem::path& database, const std::filesystem::path& png, const ContactSheetOptions& options);

}  // namespace hair
