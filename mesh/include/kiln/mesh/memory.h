// Large buffers: faulted in on every core, optionally backed by transparent huge pages.
//
// A 2048² bake touches a few hundred MB of fresh buffers (G-buffer, hits, images), and on a
// virtual machine every page fault costs microseconds. Huge pages (madvise MADV_HUGEPAGE,
// honoured when THP is "madvise" or "always") cut the faults 512-fold, but whether that pays
// depends on the kernel: on this project's machine under Linux 6.18 a third of a 2048²
// normal-map bake went to 4 KiB faults and huge pages removed most of it; under Linux 7.3 (with
// free-page reporting to the host) a first-touch huge page costs more than its 512 small ones
// (256 MB: 0.65-0.89 s against 0.15 s), and the bake after an idle pause took 0.44-0.62 s with
// them and 0.32-0.36 s without. Under 6.18's PVM (which shadows the guest's page tables) a small
// page costs 4 us populated and first written, and huge pages took the normal bake from
// 0.31-0.33 s to 0.22-0.24 s back to back (after an idle pause they broke even). So unless
// KILN_HUGE_PAGES=1 or 0 decides, a probe decides, once per process: one fresh huge page against
// small pages.
// glibc serves allocations this large with mmap, so reserving first gets untouched pages the
// hint can still apply to.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace kiln {

// Microseconds to populate (MADV_POPULATE_WRITE) and first write 2 MiB of fresh memory: as one
// huge page, or as 512 small ones (timed over 256 of them, doubled). A huge page is probed once
// only: a second would reuse the one just freed, which says nothing of a fresh one.
inline double fresh_2mib_microseconds(bool huge) {
  constexpr size_t kPage = 4096, kHuge = size_t(2) << 20;
  void* raw = mmap(nullptr, 2 * kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return 0;
  auto* p = reinterpret_cast<unsigned char*>((reinterpret_cast<uintptr_t>(raw) + kHuge - 1) & ~uintptr_t(kHuge - 1));
#if defined(MADV_HUGEPAGE) && defined(MADV_NOHUGEPAGE)
  (void)madvise(p, kHuge, huge ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
#endif
  const size_t bytes = huge ? kHuge : kHuge / 2;
  const auto start = std::chrono::steady_clock::now();
#ifdef MADV_POPULATE_WRITE
  (void)madvise(p, bytes, MADV_POPULATE_WRITE);
#endif
  for (size_t i = 0; i < bytes; i += kPage) static_cast<volatile unsigned char*>(p)[i] = 1;
  const std::chrono::duration<double, std::micro> took = std::chrono::steady_clock::now() - start;
  munmap(raw, 2 * kHuge);
  return took.count() * double(kHuge / bytes);
}

// Whether large buffers ask for huge pages (decided once): KILN_HUGE_PAGES=1 or 0 if set, else
// whether a fresh huge page costs less than its 512 small pages, measured. Under Linux 7.3 a
// fresh huge page cost 5-7 ms against 0.8-1.3 ms (2026-12-24: 0.65-0.89 s and 0.10-0.16 s per
// 256 MB); under 6.18 0.1-3.4 ms against 2 ms, and where it cost more the bake broke even.
inline bool huge_pages_wanted() {
  static const bool wanted = [] {
    const char* v = std::getenv("KILN_HUGE_PAGES");
    if (v && std::strcmp(v, "1") == 0) return true;
    if (v && std::strcmp(v, "0") == 0) return false;
    const double small = fresh_2mib_microseconds(false);
    return fresh_2mib_microseconds(true) < small;
  }();
  return wanted;
}

// Where huge_pages_wanted(), hints the kernel to back [data, data + bytes) with huge pages; no
// effect below 4 MiB or where the kernel does not support it.
inline void advise_huge_pages(void* data, size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  if (!data || bytes < (size_t(4) << 20) || !huge_pages_wanted()) return;
  uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint
#else
  (void)data, (void)bytes;
#endif
}

// Faults [data, data + bytes) in from every core, so that the kernel's faults (and, on a virtual
// machine, the host's) and its zeroing of fresh pages run in parallel rather than in the one
// thread that fills the buffer. Each thread asks the kernel to populate its part in one call
// (MADV_POPULATE_WRITE, Linux 5.14): 128 MB took 35 ms on both cores against 44 ms written a
// byte a page. Then it writes one zero byte per page (the bytes written are zeros: the buffer is
// storage, not yet elements): on this project's machine under Linux 6.18 (a PVM guest) a
// populated page still cost 4.4 us at its first write, so 64 MB populated and then filled in one
// thread took 81-87 ms, populated and touched on both cores then filled 48-55 ms. Plain
// threads, not TBB: this header also serves the image module, which links no TBB.
inline void touch_pages(void* data, size_t bytes) {
  constexpr size_t kPage = 4096, kMinPerThread = size_t(4) << 20;
  const size_t threads =
      std::max<size_t>(1, std::min<size_t>(std::thread::hardware_concurrency(), bytes / kMinPerThread));
  auto* base = static_cast<volatile unsigned char*>(data);
  auto touch = [&](size_t t) {
    const size_t begin = bytes * t / threads / kPage * kPage, end = bytes * (t + 1) / threads;
#ifdef MADV_POPULATE_WRITE
    // Whole pages inside the range: the ones it shares with other data are written below.
    const uintptr_t first = (reinterpret_cast<uintptr_t>(data) + begin + kPage - 1) & ~uintptr_t(kPage - 1);
    const uintptr_t last = (reinterpret_cast<uintptr_t>(data) + end) & ~uintptr_t(kPage - 1);
    if (last > first) (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE);
#endif
    // Then a write to every page from this thread: a hypervisor that shadows the guest's page
    // tables maps a populated page for the process only at its first access, ~4 us each.
    for (size_t i = begin; i < end; i += kPage) base[i] = 0;
    if (end > begin) base[end - 1] = 0;
  };
  if (threads < 2) return touch(0);
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(touch, t);
  touch(0);
  for (std::thread& th : pool) th.join();
}

// Gives [data, data + bytes)'s whole pages back to the kernel in 2 MiB steps (their contents
// are lost): for a buffer about to be freed on a thread of its own.
inline void release_pages(void* data, size_t bytes) {
#ifdef MADV_DONTNEED
  constexpr uintptr_t kPage = 4096, kChunk = uintptr_t(2) << 20;
  const uintptr_t first = (reinterpret_cast<uintptr_t>(data) + kPage - 1) & ~(kPage - 1);
  const uintptr_t last = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kPage - 1);
  for (uintptr_t c = first; c < last; c += kChunk)
    (void)madvise(reinterpret_cast<void*>(c), std::min<uintptr_t>(kChunk, last - c), MADV_DONTNEED);
#else
  (void)data, (void)bytes;
#endif
}

// Buffers from this size up (64 pages) are faulted in with touch_pages before they are
// written: on this project's machine a page written for the first time costs 2-8 us in its
// fault, one populated by madvise under 1 us.
inline constexpr size_t kPopulateMin = size_t(256) << 10;

// v.assign(n, value), with v's storage faulted in on every core before it is filled (and hinted
// to huge pages where wanted). On this project's machine the fault-in of fresh memory runs at
// 0.3-1.7 GB/s (first-touch huge pages, small pages), so a 2048² bake's few hundred MB of
// buffers cost a tenth of a second or more in one thread.
template <class T>
void assign_large(std::vector<T>& v, size_t n, const T& value = T()) {
  if (n * sizeof(T) >= kPopulateMin) {
    std::vector<T>().swap(v);
    v.reserve(n);
    advise_huge_pages(v.data(), n * sizeof(T));
    touch_pages(v.data(), n * sizeof(T));  // storage only: the elements are constructed below
  }
  v.assign(n, value);
}

// v.reserve(n) (a std::vector or std::string), with the storage past v's elements faulted in
// when it is large, so that what is appended or resized into it does not fault a page at a
// time. Only the part past size() is touched: touch_pages writes zero bytes into it.
template <class V>
void reserve_touched(V& v, size_t n) {
  v.reserve(n);
  using T = typename V::value_type;
  const size_t used = v.size() * sizeof(T), room = v.capacity() * sizeof(T) - used;
  if (room >= kPopulateMin) touch_pages(reinterpret_cast<unsigned char*>(v.data()) + used, room);
}

// An allocator whose value-less construct() leaves the element as allocated, for buffers that a
// parallel pass then writes completely: their pages are first touched there, on every core,
// and written once. Only for implicit-lifetime types (trivially copyable and destructible),
// whose objects the allocation itself creates.
template <class T>
struct UninitializedAllocator {
  using value_type = T;
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) {}
  T* allocate(size_t n) { return std::allocator<T>().allocate(n); }
  void deallocate(T* p, size_t n) { std::allocator<T>().deallocate(p, n); }
  template <class U>
  void construct(U*) noexcept {
    static_assert(std::is_trivially_copyable_v<U> && std::is_trivially_destructible_v<U>);
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  bool operator==(const UninitializedAllocator&) const { return true; }
};
template <class T>
using UninitializedVector = std::vector<T, UninitializedAllocator<T>>;

// v.resize(n) without writing the elements, with v's storage hinted to huge pages where wanted.
template <class T>
void resize_uninitialized(UninitializedVector<T>& v, size_t n) {
  UninitializedVector<T>().swap(v);
  v.reserve(n);
  advise_huge_pages(v.data(), n * sizeof(T));
  v.resize(n);
}

// resize_uninitialized, with the storage faulted in on every core (touch_pages) for a buffer a
// pass then writes all of: one madvise per core costs far less than a fault per page. On this
// project's machine under Linux 6.18, 64 MB took 10-13 ms populated against 135-140 ms
// written a page at a time (in one thread); under Linux 7.3, 24 ms against 36 ms.
template <class T>
void resize_touched(UninitializedVector<T>& v, size_t n) {
  resize_uninitialized(v, n);
  touch_pages(v.data(), n * sizeof(T));
}

}  // namespace kiln
