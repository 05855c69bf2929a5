#include "base/allocator_tuning.h"

#include <malloc.h>

namespace hair {

void KeepFreedMemoryForReuse() {
#ifdef M_MMAP_THRESHOLD
  // Blocks up to 256 MB come from the heap, and up to 1 GB of free heap is kept.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace hair
