#include "base/command_table.h"

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "base/errors.h"

namespace hair {
namespace {

void PrintUsage(std::string_view tool, std::string_view description, std::span<const Command> commands, std::FILE* out) {
  std::fprintf(out, "%.*s: %.*s\n\nUsage: %.*s <command> [options]   (%.*s <command> --help for its options)\n\nCommands:\n",
               int(tool.size()), tool.data(), int(description.size()), description.data(), int(tool.size()), tool.data(),
               int(tool.size()), tool.data());
  for (const Command& command : commands) {
    std::fprintf(out, "  %-10.*s %.*s\n", int(command.name.size()), command.name.data(), int(command.summary.size()),
                 command.summary.data());
  }
}

}  // namespace

int RunCommandTable(std::string_view tool, std::string_view description, std::span<const Command> commands, int argc,
                    char** argv) {
  if (argc < 2) {
    PrintUsage(tool, description, commands, stderr);
    return kExitUsage;
  }
  const std::string_view name = argv[1];
  if (name == "help" || name == "--help" || name == "-h") {
    PrintUsage(tool, description, commands, stdout);
    return kExitOk;
  }
  for (const Command& command : commands) {
    if (command.name != name) continue;
    std::string program = std::string(tool) + " " + std::string(name);
    std::vector<char*> args;
    args.push_back(program.data());
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    args.push_back(nullptr);
    try {
      return command.run(static_cast<int>(args.size() - 1), args.data());
    } catch (const IoError& e) {
      std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
      return kExitIoError;
    } catch (const FormatError& e) {
      std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
      return kExitFormatError;
    } catch (const ValueError& e) {
      std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
      return kExitValueError;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: internal error: %s\n", program.c_str(), e.what());
      return kExitInternalError;
    }
  }
  std::fprintf(stderr, "%.*s: unknown command \"%.*s\"\n\n", int(tool.size()), tool.data(), int(name.size()), name.data());
  PrintUsage(tool, description, commands, stderr);
  return kExitUsage;
}

}  // namespace hair
