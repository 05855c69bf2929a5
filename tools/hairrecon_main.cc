// hairrecon: the online side -- video in, hair model out.
#include "base/allocator_tuning.h"
#include "tools/hairrecon_commands.h"

int main(int argc, char** argv) {
  hair::KeepFreedMemoryForReuse();
  return hair::RunCommandTable("hairrecon", "video to 3D hair model", hair::HairreconCommands(), argc, argv);
}
