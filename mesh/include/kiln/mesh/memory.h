// Large buffers backed by transparent huge pages.
//
// A 2048² bake touches a few hundred MB of fresh buffers (G-buffer, hits, images). With 4 KiB
// pages the kernel takes one fault per page, and on a virtual machine each costs microseconds:
// on this project's machine a third of a 2048² normal-map bake went to page faults. Asking for
// huge pages (madvise MADV_HUGEPAGE, honoured when THP is "madvise" or "always") cuts the faults
// 512-fold. glibc serves allocations this large with mmap, so reserving first gets untouched
// pages the hint can still apply to.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace kiln {

// Hints the kernel to back [data, data + bytes) with huge pages; no effect below 4 MiB or
// where the kernel does not support it.
inline void advise_huge_pages(void* data, size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  if (!data || bytes < (size_t(4) << 20)) return;
  uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint
#else
  (void)data, (void)bytes;
#endif
}

// v.assign(n, value), with v's storage hinted to huge pages before it is first touched.
template <class T>
void assign_large(std::vector<T>& v, size_t n, const T& value = T()) {
  if (n * sizeof(T) >= (size_t(4) << 20)) {
    std::vector<T>().swap(v);
    v.reserve(n);
    advise_huge_pages(v.data(), n * sizeof(T));
  }
  v.assign(n, value);
}

}  // namespace kiln
