// Formula (3)'s sums over an interpolation set held as a bit mask over its
// candidate cube, with the cube cache's masks of the cube's known, 1 and
// other-valued nodes (cube_cache.h): shared by the general averaging
// (lightmesh_method.cpp) and the block fast path (primary_block.cpp), so both
// add the same values in the same order.
#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>
#include <glm/vec3.hpp>

#include "core/lightmesh.h"
#include "pipeline/cube_cache.h"

namespace lmm {

// Records node `bit` of a cube entry as known, with its kind of value.
inline void note_node(CubeCache::Entry e, size_t bit, const NodeStore& store, uint16_t code) {
  const uint64_t b = uint64_t(1) << (bit & 63);
  e.known[bit >> 6] |= b;
  if (code == NodeStore::kZero) return;
  const float v = code == NodeStore::kOne ? 1.0f : store.value(code);
  if (v == 1.0f)
    e.ones[bit >> 6] |= b;
  else if (v != 0.0f)
    e.other[bit >> 6] |= b;
}

// set_sum's loop for sets with values other than 0 and 1 (out of line: rare
// in most scenes).
[[gnu::noinline]] inline float mixed_sum(const uint64_t* bits, const uint64_t* on,
                                         const uint64_t* ot, size_t W, const NodeStore& store,
                                         glm::ivec3 base, const glm::ivec3* offsets) {
  float sum = 0.0f;
  for (size_t w = 0; w < W; ++w)
    for (uint64_t b = bits[w]; b; b &= b - 1) {
      const uint64_t one = b & -b;
      if (on[w] & one) {
        sum += 1.0f;
      } else if (ot[w] & one) {
        const size_t bit = w * 64 + size_t(std::countr_zero(b));
        sum += store.value(store.state(base + offsets[bit]));
      }  // else 0: adds nothing
    }
  return sum;
}

// Formula (3)'s sum over the set `bits` (words W) of a cube whose ones and
// other-valued nodes are `on` and `ot`, in bit order: the same sum whatever
// the threads did, the block held or the cache remembered.
inline float set_sum(const uint64_t* bits, const uint64_t* on, const uint64_t* ot, size_t W,
                     const NodeStore& store, glm::ivec3 base, const glm::ivec3* offsets) {
  uint64_t mixed = 0;
  int lit = 0;
  for (size_t w = 0; w < W; ++w) {
    mixed |= bits[w] & ot[w];
    lit += std::popcount(bits[w] & on[w]);
  }
  if (!mixed) return float(lit);  // every value 0 or 1: the sum in bit order, exactly
  return mixed_sum(bits, on, ot, W, store, base, offsets);
}

}  // namespace lmm
