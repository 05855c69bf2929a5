#include "base/progress_bar.h"

#include <unistd.h>

#include <cstdio>

namespace hair {

ProgressBar::ProgressBar(std::string label)
    : label_(std::move(label)), start_(std::chrono::steady_clock::now()), last_draw_(start_), terminal_(::isatty(STDERR_FILENO) == 1) {}

void ProgressBar::Update(std::size_t done, std::size_t total) {
  const auto now = std::chrono::steady_clock::now();
  const double fraction = total > 0 ? double(done) / double(total) : 1.0;
  const int decile = static_cast<int>(fraction * 10);
  // A terminal redraws one line; a log (a file, CI) gets a line at most every 5 s and the last.
  if (terminal_) {
    if (done < total && now - last_draw_ < std::chrono::milliseconds(100)) return;
  } else if (done < total && (decile == last_decile_ || now - last_draw_ < std::chrono::seconds(5))) {
    return;
  }
  last_draw_ = now;
  last_decile_ = decile;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double eta = done > 0 ? elapsed * (double(total) - double(done)) / double(done) : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(kWidth - filled), '.');
  std::fprintf(stderr, "%s%s [%s] %zu/%zu  %.0f s elapsed, ETA %.0f s%s", terminal_ ? "\r" : "", label_.c_str(), bar.c_str(), done, total,
               elapsed, eta, terminal_ ? "   " : "\n");
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (drawn_ && terminal_) std::fputc('\n', stderr);
  drawn_ = false;
}

}  // namespace hair
