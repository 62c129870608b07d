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
#include <type_traits>
#include <utility>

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

// The same, but resize() leaves new elements uninitialised: for buffers that
// are written before they are read, whose zeroing would be a serial pass
// over memory the workers are about to fault in anyway. Implicit-lifetime
// types (aggregates such as RayHitRecord, whatever their member
// initialisers say) are not constructed at all; others are default-init.
template <class T>
struct UninitHugePageAllocator : HugePageAllocator<T> {
  template <class U>
  struct rebind {
    using other = UninitHugePageAllocator<U>;
  };
  UninitHugePageAllocator() = default;
  template <class U>
  UninitHugePageAllocator(const UninitHugePageAllocator<U>&) {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    if constexpr (sizeof...(Args) == 0) {
      if constexpr (!(std::is_aggregate_v<U> && std::is_trivially_copyable_v<U>))
        ::new (static_cast<void*>(p)) U;
    } else
      ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

}  // namespace lmm
