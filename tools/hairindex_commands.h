// The subcommands of `hairindex`. Each Run* parses its arguments and calls a function of this
// library that tests call directly.
#pragma once

#include <span>

#include "base/command_table.h"

namespace hair {

int RunConvert(int argc, char** argv);
int RunStats(int argc, char** argv);
int RunExample(int argc, char** argv);
int RunSynth(int argc, char** argv);
int RunSheet(int argc, char** argv);
int RunBuild(int argc, char** argv);
int RunMerge(int argc, char** argv);
int RunInfo(int argc, char** argv);
int RunVerify(int argc, char** argv);

/// The table `hairindex` dispatches on.
std::span<const Command> HairindexCommands();

}  // namespace hair
