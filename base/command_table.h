// The command-line frame both tools share (COLMAP's exe/colmap.cc): a table of subcommands whose
// Run* functions live in the libraries, and one place that maps exceptions to exit codes.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace hair {

struct Command {
  std::string_view name;
  std::string_view summary;
  /// Receives argv with argv[0] = "<tool> <name>"; returns an exit code (errors.h).
  int (*run)(int argc, char** argv);
};

/// Dispatches argv[1] to its command. Catches every exception: IoError -> 3, FormatError -> 4,
/// ValueError -> 5, anything else -> 1; prints "tool: error: message" to stderr.
int RunCommandTable(std::string_view tool, std::string_view description, std::span<const Command> commands, int argc,
                    char** argv);

}  // namespace hair
