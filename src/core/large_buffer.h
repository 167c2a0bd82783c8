// Allocation for frame-sized buffers. Page faults are expensive (≈13 µs per 4 KiB page measured on
// the project's VMs, so a 1080p float film costs ~100 ms in faults alone): this allocator asks for
// transparent huge pages and leaves elements default-initialised (no zeroing pass), so the pages
// are first touched by the parallel pass that writes them.
#pragma once
#include <sys/mman.h>

#include <cstdlib>
#include <new>
#include <vector>

namespace glint {

template <class T>
struct FrameAllocator {
  using value_type = T;
  static constexpr size_t kHugePage = size_t(2) << 20;

  FrameAllocator() = default;
  template <class U>
  FrameAllocator(const FrameAllocator<U>&) {}

  T* allocate(size_t n) {
    size_t bytes = n * sizeof(T);
    // Below one huge page, 4 KiB pages: a huge-page fault zeroes 2 MiB (and may compact memory
    // first), which for 1.25 MiB set-up chunks made a 5 M-triangle first frame 490 → 1380 ms.
    if (bytes < kHugePage) {
      void* p = std::malloc(bytes ? bytes : 1);
      if (!p) throw std::bad_alloc();
      return static_cast<T*>(p);
    }
    size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: ignored where THP is off
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t) { std::free(p); }

  // Default-initialise: for trivial types this writes nothing.
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) { ::new (static_cast<void*>(p)) U; }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) { ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...); }

  template <class U>
  bool operator==(const FrameAllocator<U>&) const { return true; }
};

template <class T>
using FrameVector = std::vector<T, FrameAllocator<T>>;

}  // namespace glint
