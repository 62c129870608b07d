// A per-thread memo of what one light mesh knows of its candidate cubes. For a
// key (light, base), bit masks over the K^3 cube whose corner is `base` (bit
// order of the interpolation sets): which nodes are known, which of those hold
// exactly 1, which a value other than 0 and 1. A node's value never changes
// once known, so a mask bit once set stays true. Neighbouring pixel blocks
// mostly share a base (with h = 2 a base spans several blocks), and formula
// (3) over a cube already seen then needs no node-store lookup at all: the
// mean of a set of 0/1 values is a popcount.
// Direct mapped: a key that collides evicts the entry; only speed depends on
// the hit rate, never a value.
#pragma once
#include <algorithm>
#include <cstdint>
#include <glm/vec3.hpp>
#include <vector>

namespace lmm {

class CubeCache {
 public:
  struct Entry {
    uint64_t* known;
    uint64_t* ones;
    uint64_t* other;
  };

  // The calling thread's cache for light mesh `owner` (a process-unique id)
  // with `words` 64-bit words per cube mask; emptied when either differs from
  // the previous call's on this thread.
  static CubeCache& local(uint64_t owner, int words) {
    thread_local CubeCache cache;
    if (cache.owner_ != owner || cache.words_ != words) cache.reset(owner, words);
    return cache;
  }

  // The entry of (light, base): its masks are all zero if it was not held.
  [[gnu::always_inline]] Entry get(int light, glm::ivec3 base) {
    const uint32_t h = (uint32_t(base.x) * 73856093u) ^ (uint32_t(base.y) * 19349663u) ^
                       (uint32_t(base.z) * 83492791u) ^ (uint32_t(light) * 2654435761u);
    const size_t slot = (h ^ (h >> 15)) & (kEntries - 1);
    Key& k = keys_[slot];
    uint64_t* m = &masks_[slot * 3 * size_t(words_)];
    const Key want{base.x, base.y, base.z, light};
    if (!(k == want)) {
      k = want;
      std::fill(m, m + 3 * size_t(words_), 0);
    }
    return {m, m + words_, m + 2 * size_t(words_)};
  }

 private:
  // Per thread: 96 * words KiB of masks. 1024 entries thrashed on garden
  // 1024^2 (a tile row of a thread's work holds about that many (light, base)).
  static constexpr size_t kEntries = 4096;
  struct Key {
    int x, y, z, light;
    bool operator==(const Key& o) const {
      return x == o.x && y == o.y && z == o.z && light == o.light;
    }
  };
  void reset(uint64_t owner, int words) {
    owner_ = owner, words_ = words;
    keys_.assign(kEntries, Key{0, 0, 0, -1});  // light -1: no entry
    masks_.assign(kEntries * 3 * size_t(words), 0);
  }
  uint64_t owner_ = 0;  // ids start at 1
  int words_ = 0;
  std::vector<Key> keys_;
  std::vector<uint64_t> masks_;
};

}  // namespace lmm
