// Process-wide allocator settings for the command-line tools and benchmarks (not for libraries).
#pragma once

namespace hair {

/// Makes glibc's allocator keep freed memory for reuse. By default a block above 128 kB (a style's
/// samples, its k-d tree) is mmapped and, when freed, returned to the kernel, so the next one is
/// page-faulted afresh; on virtual machines that costs more than the work. Measured on the 2-core
/// VM, per style: reading samples 1.64 -> 0.97 ms, building its k-d tree 4.6 -> 2.0 ms
/// (benchmarks/RESULTS.md). Call once at the start of main().
void KeepFreedMemoryForReuse();

}  // namespace hair
