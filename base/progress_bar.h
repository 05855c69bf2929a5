// The CLIs' progress bar with ETA, drawn on stderr (libraries report through ProgressCallback).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace hair {

class ProgressBar {
 public:
  /// @param label  shown before the bar, e.g. "synth".
  explicit ProgressBar(std::string label);
  /// Redraws at most ten times a second on a terminal; when stderr is not one (a log file, CI),
  /// writes a line at most every 5 seconds (and only on a new 10%), and the last one.
  void Update(std::size_t done, std::size_t total);
  /// Ends the line.
  void Finish();

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool terminal_ = false;
  int last_decile_ = -1;
  bool drawn_ = false;
};

}  // namespace hair
