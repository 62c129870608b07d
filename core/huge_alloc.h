// An allocator for the big per-pixel buffers (hit records, images, light-mesh
// masks). Page faults are expensive on the virtual machines we run on
// (measured: a fifth of the profile of a 2048^2 render was first-touch faults), so large
// blocks are 2 MiB-aligned and marked MADV_HUGEPAGE: one fault per 2 MiB
// instead of per 4 KiB. Small blocks use plain malloc.
#pragma once
#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>

namespace lmm {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr size_t kHuge = size_t(2) << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    void* p = nullptr;
    if (bytes >= 2 * kHuge) {
      p = std::aligned_alloc(kHuge, (bytes + kHuge - 1) / kHuge * kHuge);
      if (p) ::madvise(p, bytes, MADV_HUGEPAGE);  // a hint: failure is harmless
    } else {
      p = std::malloc(bytes ? bytes : 1);
    }
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t) noexcept { std::free(p); }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const {
    return true;
  }
};

}  // namespace lmm
