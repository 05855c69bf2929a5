// CLI11 parsing with the project's exit codes. Include only from the *_commands.cc files:
// CLI11 costs seconds per translation unit.
#pragma once

#include <CLI/CLI.hpp>

#include "base/errors.h"

namespace hair {

/// Parses argv into `app`. On --help returns false with *exit_code = 0; on a usage error prints
/// CLI11's message and returns false with *exit_code = kExitUsage.
inline bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code) {
  try {
    app.parse(argc, argv);
    return true;
  } catch (const CLI::ParseError& e) {
    *exit_code = app.exit(e) == 0 ? kExitOk : kExitUsage;
    return false;
  }
}

}  // namespace hair
