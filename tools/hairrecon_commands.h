// The subcommands of `hairrecon`. Each Run* parses its arguments and calls a library function.
#pragma once

#include <span>

#include "base/command_table.h"

namespace hair {

int RunCameras(int argc, char** argv);
int RunQuery(int argc, char** argv);
int RunMakeQuery(int argc, char** argv);
int RunRender(int argc, char** argv);
int RunRenderSet(int argc, char** argv);
int RunRun(int argc, char** argv);
int RunReport(int argc, char** argv);
int RunSegment(int argc, char** argv);

/// The table `hairrecon` dispatches on.
std::span<const Command> HairreconCommands();

}  // namespace hair
