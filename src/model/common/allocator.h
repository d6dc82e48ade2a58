#pragma once
// The allocator of a program that runs many large fits. glibc hands blocks above 128 kB back
// to the kernel when they are freed (munmap, or trimming the heap's top), so each fit of 1e5
// points faults its ~10 MB of vectors (rows, residuals, leverages, Cook's distances) back in
// page by page, and on a virtual machine those faults are most of the fit: the default
// throttle fit at 1e5 points took 27 ms, 13 ms with the memory kept. The programs (the
// command line, the bench) call this first; the library does not (a program that embeds it
// chooses its own allocator).

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mvemcal {

// Large blocks from the heap (not mmap) up to 32 MB (glibc's ceiling on 64-bit systems), and
// the heap's top kept up to 256 MB. Where glibc refuses the first, neither is set (the trim
// threshold alone would freeze the mmap threshold at its 128 kB start).
inline void KeepFreedMemoryForReuse() {
#if defined(__GLIBC__)
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1) mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

}  // namespace mvemcal
