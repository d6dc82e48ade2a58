#pragma once
// The storage of a log column. A million-row log fills tens of megabytes of fresh memory,
// and on this project's machines the page faults of that first touch (one per 4 KiB) cost
// more than parsing the file (measured: 260 ms for 72 MB). Buffers of 4 MiB and more are
// therefore mapped 2 MiB-aligned and marked for transparent huge pages, one fault per 2 MiB;
// smaller ones come from operator new as usual.

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace mvemcal {

template <typename T>
struct LargeBufferAllocator {
  using value_type = T;

  LargeBufferAllocator() = default;
  template <typename U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept {}  // NOLINT: rebinding

  static constexpr size_t kThreshold = size_t{4} << 20;
  static constexpr uintptr_t kHuge = uintptr_t{2} << 20;

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= kThreshold) {
      const size_t length = RoundUp(bytes);
      void* raw =
          mmap(nullptr, length + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (raw == MAP_FAILED) throw std::bad_alloc();
      const uintptr_t raw_begin = reinterpret_cast<uintptr_t>(raw);
      const uintptr_t begin = (raw_begin + kHuge - 1) & ~(kHuge - 1);
      const uintptr_t end = begin + length;
      if (begin > raw_begin) munmap(raw, begin - raw_begin);
      if (raw_begin + length + kHuge > end) {
        munmap(reinterpret_cast<void*>(end), raw_begin + length + kHuge - end);
      }
      madvise(reinterpret_cast<void*>(begin), length, MADV_HUGEPAGE);
      return reinterpret_cast<T*>(begin);
    }
#endif
    return static_cast<T*>(::operator new(bytes));
  }

  void deallocate(T* p, size_t n) noexcept {
    const size_t bytes = n * sizeof(T);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= kThreshold) {
      munmap(p, RoundUp(bytes));
      return;
    }
#endif
    ::operator delete(p);
  }

  friend bool operator==(const LargeBufferAllocator&, const LargeBufferAllocator&) { return true; }
  friend bool operator!=(const LargeBufferAllocator&, const LargeBufferAllocator&) { return false; }

 private:
  static size_t RoundUp(size_t bytes) { return (bytes + kHuge - 1) & ~(kHuge - 1); }
};

// One column of a dyno log, SI values, one per row.
using Column = std::vector<double, LargeBufferAllocator<double>>;

}  // namespace mvemcal
