// hairindex: the offline side -- strand files, procedural databases and their indexes.
#include "base/allocator_tuning.h"
#include "tools/hairindex_commands.h"

int main(int argc, char** argv) {
  hair::KeepFreedMemoryForReuse();
  return hair::RunCommandTable("hairindex", "hairstyle database tools (formats, statistics, indexing)",
                               hair::HairindexCommands(), argc, argv);
}
