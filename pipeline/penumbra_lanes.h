// The vector loops of `--penumbra light` (pipeline/penumbra.h): which nodes
// of a ball or a brick a point needs, for many nodes or points at once. Each
// has an AVX-512 version (used where the build has it) beside the portable
// one, with the same products and sums in the same order (the build has
// -ffp-contract=off): both give the same bits (tests/test_penumbra_lanes.cpp).
#pragma once
#include <cstdint>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace lmm {

// Up to 16 points as the lanes of a vector: positions, shading normals and
// squared radii (< 0: no point there); row() sets, for one row of nodes
// (y, z fixed), the squared distance and the normal's product over y and z.
struct BallLanes {
  alignas(64) float px[16], py[16], pz[16], nx[16], ny[16], nz[16], r2[16];
  alignas(64) float yz2[16], nyz[16];
  void row(float Y, float Z) {
    for (int k = 0; k < 16; ++k) {
      const float fy = Y - py[k], fz = Z - pz[k];
      yz2[k] = fy * fy + fz * fz, nyz[k] = ny[k] * fy + nz[k] * fz;
    }
  }
};

// Bit k: lane k's ball holds the node at X on the current row (squared
// distance < r2) and the node lies in front of the lane's tangent plane by
// more than `margin`. Inline: it runs once per node of a ball.
inline uint32_t ball_node_lanes_portable(const BallLanes& b, float X, float margin) {
  uint32_t m = 0;
  for (int k = 0; k < 16; ++k) {
    const float fx = X - b.px[k];
    const bool in = (fx * fx + b.yz2[k] < b.r2[k]) & (b.nx[k] * fx + b.nyz[k] > margin);
    m |= uint32_t(in) << k;
  }
  return m;
}

#if defined(__AVX512F__)
inline uint32_t ball_node_lanes(const BallLanes& b, float X, float margin) {
  const __m512 fx = _mm512_sub_ps(_mm512_set1_ps(X), _mm512_load_ps(b.px));
  const __m512 d2 = _mm512_add_ps(_mm512_mul_ps(fx, fx), _mm512_load_ps(b.yz2));
  const __m512 s = _mm512_add_ps(_mm512_mul_ps(_mm512_load_ps(b.nx), fx), _mm512_load_ps(b.nyz));
  const __mmask16 in = _mm512_cmp_ps_mask(d2, _mm512_load_ps(b.r2), _CMP_LT_OQ);
  return uint32_t(_mm512_mask_cmp_ps_mask(in, s, _mm512_set1_ps(margin), _CMP_GT_OQ));
}
#else
inline uint32_t ball_node_lanes(const BallLanes& b, float X, float margin) {
  return ball_node_lanes_portable(b, X, margin);
}
#endif

// Per lane, what the candidates found so far hold: the first one's value,
// how many, and whether any differs from the first (bit k of `mixed`).
struct SetLanes {
  alignas(64) float first[16] = {};
  alignas(64) int32_t count[16] = {};
  uint32_t seen = 0, mixed = 0;
};
// A candidate of value v for the lanes of m.
inline void note_candidate_portable(SetLanes& s, uint32_t m, float v) {
  for (int k = 0; k < 16; ++k) {
    if (!((m >> k) & 1u)) continue;
    if (!((s.seen >> k) & 1u))
      s.first[k] = v;
    else if (s.first[k] != v)
      s.mixed |= 1u << k;
    ++s.count[k];
  }
  s.seen |= m;
}
#if defined(__AVX512F__)
inline void note_candidate(SetLanes& s, uint32_t m, float v) {
  const __m512 V = _mm512_set1_ps(v);
  const __m512 first = _mm512_load_ps(s.first);
  s.mixed |= uint32_t(_mm512_mask_cmp_ps_mask(__mmask16(m & s.seen), first, V, _CMP_NEQ_UQ));
  _mm512_store_ps(s.first, _mm512_mask_mov_ps(first, __mmask16(m & ~s.seen), V));
  const __m512i c = _mm512_load_si512(s.count);
  _mm512_store_si512(s.count, _mm512_mask_add_epi32(c, __mmask16(m), c, _mm512_set1_epi32(1)));
  s.seen |= m;
}
#else
inline void note_candidate(SetLanes& s, uint32_t m, float v) {
  note_candidate_portable(s, m, v);
}
#endif

// One 4x4x4 brick of nodes for one point p with normal n: X, Y, Z the nodes'
// coordinates along each axis (4 each; node i = x + 4 y + 16 z), `box` the
// nodes to consider. Bit i: node i is in box, |x_i - p|^2 < s2 and
// n . (x_i - p) > eps, with x_i - p's products summed as (x + y) + z.
struct BrickQuery {
  float X[4], Y[4], Z[4];
  float p[3], n[3], s2, eps;
  uint64_t box;
};
uint64_t brick_node_mask(const BrickQuery& q);
uint64_t brick_node_mask_portable(const BrickQuery& q);

// The nodes i of a 4x4x4 brick with lo <= (x, y, z) <= hi (brick-local).
uint64_t brick_box_mask(int lox, int loy, int loz, int hix, int hiy, int hiz);

}  // namespace lmm
