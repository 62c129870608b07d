// What ThreadSanitizer needs to see inside Debian's TBB, which is not built
// with it (the `tsan` preset; tests/CMakeLists.txt links this library into
// lmm_tsan_tests ahead of libtbb).
//
// TBB hands tasks from thread to thread and recycles their memory inside
// libtbb, whose atomics TSan does not see: without help, every read in a
// task of data written before the parallel_for (and every reuse of a task
// object's memory) is reported as a race. Two kinds of help, both ordering
// that TBB really provides, neither hiding an access:
//  1. TBB's own annotations for thread-checking tools (Intel's ITT API):
//     our code is compiled with TBB_USE_PROFILING_TOOLS=2, so TBB's headers
//     report each spawn, join and reference-count release, and libtbb
//     reports its task-pool hand-offs, to a collector library it loads from
//     INTEL_LIBITTNOTIFY64. This library is that collector: "releasing"
//     becomes __tsan_release and "acquired" __tsan_acquire on the same
//     address. Its constructor sets INTEL_LIBITTNOTIFY64 to itself and
//     INTEL_ITTNOTIFY_GROUPS=sync, before TBB's first use reads them.
//  2. TBB's memory pools (task objects, cache-aligned blocks, possibly from
//     libtbbmalloc, also uninstrumented): a block freed on one thread and
//     handed out again on another is ordered by the pool; the wrappers below
//     release a block's address when it is freed and acquire it when it is
//     handed out, as a real malloc/free pair would be ordered.
#include <dlfcn.h>
#include <oneapi/tbb/detail/_small_object_pool.h>
#include <sanitizer/tsan_interface.h>
#include <tbb/cache_aligned_allocator.h>

#include <cstdio>
#include <cstdlib>

namespace {

template <class F>
F real(const char* mangled) {
  void* f = dlsym(RTLD_NEXT, mangled);
  if (!f) {
    std::fprintf(stderr, "tbb_tsan: %s not found in libtbb\n", mangled);
    std::abort();
  }
  return reinterpret_cast<F>(f);
}

__attribute__((constructor)) void point_tbb_here() {
  Dl_info self{};
  if (dladdr(reinterpret_cast<void*>(&point_tbb_here), &self) && self.dli_fname) {
    setenv("INTEL_LIBITTNOTIFY64", self.dli_fname, 0);
    setenv("INTEL_ITTNOTIFY_GROUPS", "sync", 0);
  }
}

}  // namespace

// The ITT collector's calls (version 1: __itt_api_version present, each
// call found by name). Only the sync group is asked for.
extern "C" {
__attribute__((visibility("default"))) void __itt_api_version() {}
__attribute__((visibility("default"))) void __itt_sync_prepare(void*) {}
__attribute__((visibility("default"))) void __itt_sync_cancel(void*) {}
__attribute__((visibility("default"))) void __itt_sync_acquired(void* addr) {
  __tsan_acquire(addr);
}
__attribute__((visibility("default"))) void __itt_sync_releasing(void* addr) {
  __tsan_release(addr);
}
}

namespace tbb::detail::r1 {

void* allocate(d1::small_object_pool*& pool, std::size_t n, const d1::execution_data& ed) {
  static const auto f =
      real<void* (*)(d1::small_object_pool*&, std::size_t, const d1::execution_data&)>(
          "_ZN3tbb6detail2r18allocateERPNS0_2d117small_object_poolEmRKNS2_14execution_dataE");
  void* p = f(pool, n, ed);
  __tsan_acquire(p);
  return p;
}

void* allocate(d1::small_object_pool*& pool, std::size_t n) {
  static const auto f = real<void* (*)(d1::small_object_pool*&, std::size_t)>(
      "_ZN3tbb6detail2r18allocateERPNS0_2d117small_object_poolEm");
  void* p = f(pool, n);
  __tsan_acquire(p);
  return p;
}

void deallocate(d1::small_object_pool& pool, void* p, std::size_t n, const d1::execution_data& ed) {
  static const auto f =
      real<void (*)(d1::small_object_pool&, void*, std::size_t, const d1::execution_data&)>(
          "_ZN3tbb6detail2r110deallocateERNS0_2d117small_object_poolEPvmRKNS2_14execution_dataE");
  __tsan_release(p);
  f(pool, p, n, ed);
}

void deallocate(d1::small_object_pool& pool, void* p, std::size_t n) {
  static const auto f = real<void (*)(d1::small_object_pool&, void*, std::size_t)>(
      "_ZN3tbb6detail2r110deallocateERNS0_2d117small_object_poolEPvm");
  __tsan_release(p);
  f(pool, p, n);
}

void* cache_aligned_allocate(std::size_t size) {
  static const auto f = real<void* (*)(std::size_t)>("_ZN3tbb6detail2r122cache_aligned_allocateEm");
  void* p = f(size);
  __tsan_acquire(p);
  return p;
}

void cache_aligned_deallocate(void* p) {
  static const auto f = real<void (*)(void*)>("_ZN3tbb6detail2r124cache_aligned_deallocateEPv");
  if (p) __tsan_release(p);
  f(p);
}

}  // namespace tbb::detail::r1
