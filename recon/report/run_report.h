// report.html (issue 20): one page to look at a run, self-contained and working offline from
// file://. It is made from the run folder's files alone, so `hairrecon report RUN_DIR` rebuilds
// it and `hairrecon run` writes it last. Beside the run's files:
//   report.html            the page: summary, warnings, frames beside the reconstruction drawn
//                          from the same estimated cameras, the hair masks, orientation maps and
//                          traced strands, the top styles with their distances, a 3D viewer of
//                          hair and head, the stages' times and run.json's parameters
//   report/                its pictures (JPEG), viewer-data.js (the 3D layers as base64 arrays),
//                          report-viewer.js (the project's viewer) and three.min.js (three.js,
//                          copied from where scripts/install-deps.sh put it; without it the page
//                          says the 3D view is off)
// What a run lacks (no hair without an index, no cameras after a failed stage A) is left out of
// the page with a line that says so.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"

namespace hair {

/// Where three.js's `three.min.js` is looked for: $HAIR_THREE_JS, else the copy the install
/// script puts in the source tree (`.web/node_modules/three/build/three.min.js`).
std::filesystem::path DefaultThreeJs();

struct RunReportOptions {
  /// Registered frames shown beside the reconstruction, spread over the video.
  int frames = 6;
  /// Width of the frames and renders on the page, pixels.
  int frame_width = 320;
  /// Top styles shown with thumbnails (retrieval.json ranks at most its K).
  int styles = 20;
  /// At most this many of the output's strands in the 3D viewer (every n-th strand).
  int viewer_strands = 4000;
  /// three.js (`three.min.js`, a UMD build); absent: the page has no 3D view and says so.
  std::filesystem::path three_js = DefaultThreeJs();

  /// Throws ValueError on a non-positive count or size.
  void Check() const;
};

struct RunReportResult {
  std::filesystem::path html;          // RUN/report.html
  std::uintmax_t bytes = 0;            // report.html and report/ together.
  double seconds = 0;
  bool viewer = false;                 // three.js was found and copied.
  std::size_t frames = 0, styles = 0;  // Frames and styles shown.
  std::vector<std::string> notes;      // What the page leaves out, and why.
};

/// Writes RUN/report.html and RUN/report/ from the run folder `run`. The pictures are made in a
/// temporary folder that replaces report/ when complete, then the page is written atomically.
/// Throws IoError when `run` holds no run.json (not a run folder) or a file cannot be read or
/// written, FormatError when run.json or another of the run's files is malformed.
RunReportResult WriteRunReport(const std::filesystem::path& run, const RunReportOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace hair
