// The vector loops of `--penumbra light` (pipeline/penumbra.h): which nodes
// of a ball or a brick a point needs, for many nodes or points at once. Each
// has an AVX-512 version and an AVX2 one (two 8-lane halves; the build uses
// the widest it has) beside the portable one, with the same products and
// sums in the same order (the build has -ffp-contract=off): all give the same
// bits (tests/test_penumbra_lanes.cpp, run by each build on its own kind).
#pragma once
#include <cstdint>

#if defined(__AVX512F__) || defined(__AVX2__)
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
#elif defined(__AVX2__)
inline uint32_t ball_node_lanes(const BallLanes& b, float X, float margin) {
  const __m256 x = _mm256_set1_ps(X), mg = _mm256_set1_ps(margin);
  uint32_t m = 0;
  for (int h = 0; h < 16; h += 8) {
    const __m256 fx = _mm256_sub_ps(x, _mm256_load_ps(b.px + h));
    const __m256 d2 = _mm256_add_ps(_mm256_mul_ps(fx, fx), _mm256_load_ps(b.yz2 + h));
    const __m256 s =
        _mm256_add_ps(_mm256_mul_ps(_mm256_load_ps(b.nx + h), fx), _mm256_load_ps(b.nyz + h));
    const __m256 in = _mm256_and_ps(_mm256_cmp_ps(d2, _mm256_load_ps(b.r2 + h), _CMP_LT_OQ),
                                    _mm256_cmp_ps(s, mg, _CMP_GT_OQ));
    m |= uint32_t(_mm256_movemask_ps(in)) << h;
  }
  return m;
}
#else
inline uint32_t ball_node_lanes(const BallLanes& b, float X, float margin) {
  return ball_node_lanes_portable(b, X, margin);
}
#endif

// One point's ball on one row of up to 16 nodes (X: their x coordinates,
// count of them): bit i, the node at X[i] passes the test ball_node_lanes
// makes for a lane holding that point, with the same products and sums
// (yz2, nyz: the row's y and z terms, as BallLanes::row makes them). A lone
// point's candidates go through it (nodes as the lanes instead of points).
inline uint32_t row_node_mask_portable(const float* X, int count, float px, float nx, float yz2,
                                       float nyz, float r2, float margin) {
  uint32_t m = 0;
  for (int i = 0; i < count; ++i) {
    const float fx = X[i] - px;
    const bool in = (fx * fx + yz2 < r2) & (nx * fx + nyz > margin);
    m |= uint32_t(in) << i;
  }
  return m;
}
#if defined(__AVX512F__)
inline uint32_t row_node_mask(const float* X, int count, float px, float nx, float yz2, float nyz,
                              float r2, float margin) {
  const __mmask16 valid = __mmask16((1u << count) - 1u);
  const __m512 fx = _mm512_sub_ps(_mm512_maskz_loadu_ps(valid, X), _mm512_set1_ps(px));
  const __m512 d2 = _mm512_add_ps(_mm512_mul_ps(fx, fx), _mm512_set1_ps(yz2));
  const __m512 s = _mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(nx), fx), _mm512_set1_ps(nyz));
  const __mmask16 in = _mm512_mask_cmp_ps_mask(valid, d2, _mm512_set1_ps(r2), _CMP_LT_OQ);
  return uint32_t(_mm512_mask_cmp_ps_mask(in, s, _mm512_set1_ps(margin), _CMP_GT_OQ));
}
#elif defined(__AVX2__)
inline uint32_t row_node_mask(const float* X, int count, float px, float nx, float yz2, float nyz,
                              float r2, float margin) {
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  uint32_t m = 0;
  for (int h = 0; h < count; h += 8) {
    // Lanes at or past count: not loaded (maskload reads nothing there).
    const __m256i load = _mm256_cmpgt_epi32(_mm256_set1_epi32(count - h), lane);
    const __m256 fx = _mm256_sub_ps(_mm256_maskload_ps(X + h, load), _mm256_set1_ps(px));
    const __m256 d2 = _mm256_add_ps(_mm256_mul_ps(fx, fx), _mm256_set1_ps(yz2));
    const __m256 s = _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(nx), fx), _mm256_set1_ps(nyz));
    const __m256 in =
        _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(d2, _mm256_set1_ps(r2), _CMP_LT_OQ),
                                    _mm256_cmp_ps(s, _mm256_set1_ps(margin), _CMP_GT_OQ)),
                      _mm256_castsi256_ps(load));
    m |= uint32_t(_mm256_movemask_ps(in)) << h;
  }
  return m;
}
#else
inline uint32_t row_node_mask(const float* X, int count, float px, float nx, float yz2, float nyz,
                              float r2, float margin) {
  return row_node_mask_portable(X, count, px, nx, yz2, nyz, r2, margin);
}
#endif

// Up to 16 balls cut by the rows of a lattice (coordinates in steps):
// centres q and squared radii rr (< 0: no ball). slab(z) keeps each ball's
// squared radius left in the plane z; row_span gives the x-range, in steps,
// that the balls cover on the row y of that plane (false: none).
struct RowLanes {
  alignas(64) float qx[16], qy[16], qz[16], rr[16];
  alignas(64) float ry2[16];
  bool slab(float z) {
    // An OR of compares, not a running maximum: GCC vectorises the one and
    // not the other (a chain of sixteen scalar maxima per plane).
    int any = 0;
    for (int k = 0; k < 16; ++k) {
      const float dz = z - qz[k];
      ry2[k] = rr[k] - dz * dz;
      any |= ry2[k] >= 0.0f;
    }
    return any != 0;
  }
};
inline bool row_span_portable(const RowLanes& r, float y, float& x0, float& x1) {
  float lo = 0.0f, hi = -1.0f;
  bool any = false;
  for (int k = 0; k < 16; ++k) {
    const float dy = y - r.qy[k], rx2 = r.ry2[k] - dy * dy;
    if (!(rx2 >= 0.0f)) continue;
    const float rx = __builtin_sqrtf(rx2), a = r.qx[k] - rx, b = r.qx[k] + rx;
    lo = any && lo < a ? lo : a, hi = any && hi > b ? hi : b, any = true;
  }
  x0 = lo, x1 = hi;
  return any;
}
#if defined(__AVX512F__)
// The least of 16 lanes. The zero-masked forms throughout: GCC 12 warns of
// an uninitialised operand in the unmasked ones' own header.
inline float reduce_min(__m512 v) {
  const __mmask16 all = 0xFFFF;
  v = _mm512_maskz_min_ps(all, v, _mm512_maskz_shuffle_f32x4(all, v, v, 0x4E));
  v = _mm512_maskz_min_ps(all, v, _mm512_maskz_shuffle_f32x4(all, v, v, 0xB1));
  v = _mm512_maskz_min_ps(all, v, _mm512_maskz_permute_ps(all, v, 0x4E));
  v = _mm512_maskz_min_ps(all, v, _mm512_maskz_permute_ps(all, v, 0xB1));
  return _mm512_cvtss_f32(v);
}
inline bool row_span(const RowLanes& r, float y, float& x0, float& x1) {
  const __m512 dy = _mm512_sub_ps(_mm512_set1_ps(y), _mm512_load_ps(r.qy));
  const __m512 rx2 = _mm512_sub_ps(_mm512_load_ps(r.ry2), _mm512_mul_ps(dy, dy));
  const __mmask16 m = _mm512_cmp_ps_mask(rx2, _mm512_setzero_ps(), _CMP_GE_OQ);
  if (!m) return false;
  const __m512 rx = _mm512_maskz_sqrt_ps(m, rx2);
  const __m512 qx = _mm512_load_ps(r.qx), inf = _mm512_set1_ps(__builtin_inff());
  // Lanes without a chord: +inf to both minima.
  x0 = reduce_min(_mm512_mask_blend_ps(m, inf, _mm512_sub_ps(qx, rx)));
  x1 = -reduce_min(
      _mm512_mask_blend_ps(m, inf, _mm512_sub_ps(_mm512_setzero_ps(), _mm512_add_ps(qx, rx))));
  return true;
}
#elif defined(__AVX2__)
// The least of 8 lanes.
inline float reduce_min(__m256 v) {
  __m128 b = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  b = _mm_min_ps(b, _mm_movehl_ps(b, b));
  b = _mm_min_ss(b, _mm_shuffle_ps(b, b, 1));
  return _mm_cvtss_f32(b);
}
inline bool row_span(const RowLanes& r, float y, float& x0, float& x1) {
  const __m256 Y = _mm256_set1_ps(y), zero = _mm256_setzero_ps(),
               inf = _mm256_set1_ps(__builtin_inff());
  __m256 lo = inf, nhi = inf;
  int any = 0;
  for (int h = 0; h < 16; h += 8) {
    const __m256 dy = _mm256_sub_ps(Y, _mm256_load_ps(r.qy + h));
    const __m256 rx2 = _mm256_sub_ps(_mm256_load_ps(r.ry2 + h), _mm256_mul_ps(dy, dy));
    const __m256 in = _mm256_cmp_ps(rx2, zero, _CMP_GE_OQ);
    any |= _mm256_movemask_ps(in);
    const __m256 rx = _mm256_sqrt_ps(_mm256_and_ps(rx2, in));  // 0 where no chord
    const __m256 qx = _mm256_load_ps(r.qx + h);
    // Lanes without a chord: +inf to both minima.
    lo = _mm256_min_ps(lo, _mm256_blendv_ps(inf, _mm256_sub_ps(qx, rx), in));
    nhi = _mm256_min_ps(nhi, _mm256_blendv_ps(inf, _mm256_sub_ps(zero, _mm256_add_ps(qx, rx)), in));
  }
  if (!any) return false;
  x0 = reduce_min(lo), x1 = -reduce_min(nhi);
  return true;
}
#else
inline bool row_span(const RowLanes& r, float y, float& x0, float& x1) {
  return row_span_portable(r, y, x0, x1);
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
#elif defined(__AVX2__)
// Lanes of an 8-bit mask as all-ones or zero 32-bit lanes.
inline __m256i lane_mask8(uint32_t bits) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(int(bits)), bit), bit);
}
inline void note_candidate(SetLanes& s, uint32_t m, float v) {
  const __m256 V = _mm256_set1_ps(v);
  for (int h = 0; h < 16; h += 8) {
    const uint32_t mh = (m >> h) & 0xFFu, seen = (s.seen >> h) & 0xFFu;
    if (!mh) continue;
    const __m256 first = _mm256_load_ps(s.first + h);
    const uint32_t differ = uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(first, V, _CMP_NEQ_UQ)));
    s.mixed |= (differ & mh & seen) << h;
    _mm256_store_ps(s.first + h,
                    _mm256_blendv_ps(first, V, _mm256_castsi256_ps(lane_mask8(mh & ~seen))));
    const __m256i c = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.count + h));
    // The mask's lanes are -1: subtracting them counts one.
    _mm256_store_si256(reinterpret_cast<__m256i*>(s.count + h),
                       _mm256_sub_epi32(c, lane_mask8(mh)));
  }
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
