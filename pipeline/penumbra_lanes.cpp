// See penumbra_lanes.h.
#include "pipeline/penumbra_lanes.h"

namespace lmm {

uint64_t brick_node_mask_portable(const BrickQuery& q) {
  uint64_t m = 0;
  for (int i = 0; i < 64; ++i) {
    if (!((q.box >> i) & 1u)) continue;
    const float dx = q.X[i & 3] - q.p[0], dy = q.Y[(i >> 2) & 3] - q.p[1],
                dz = q.Z[i >> 4] - q.p[2];
    const float d2 = (dx * dx + dy * dy) + dz * dz;
    const float s = (q.n[0] * dx + q.n[1] * dy) + q.n[2] * dz;
    if (d2 < q.s2 && s > q.eps) m |= uint64_t(1) << i;
  }
  return m;
}

uint64_t brick_box_mask(int lox, int loy, int loz, int hix, int hiy, int hiz) {
  uint64_t row = 0, slice = 0, m = 0;
  for (int x = lox; x <= hix; ++x) row |= uint64_t(1) << x;
  for (int y = loy; y <= hiy; ++y) slice |= row << (4 * y);
  for (int z = loz; z <= hiz; ++z) m |= slice << (16 * z);
  return m;
}

#if defined(__AVX512F__)
uint64_t brick_node_mask(const BrickQuery& q) {
  // One z-slice of 16 nodes (x fastest) per vector.
  const __m512 X = _mm512_setr_ps(q.X[0], q.X[1], q.X[2], q.X[3], q.X[0], q.X[1], q.X[2], q.X[3],
                                  q.X[0], q.X[1], q.X[2], q.X[3], q.X[0], q.X[1], q.X[2], q.X[3]);
  const __m512 Y = _mm512_setr_ps(q.Y[0], q.Y[0], q.Y[0], q.Y[0], q.Y[1], q.Y[1], q.Y[1], q.Y[1],
                                  q.Y[2], q.Y[2], q.Y[2], q.Y[2], q.Y[3], q.Y[3], q.Y[3], q.Y[3]);
  const __m512 dx = _mm512_sub_ps(X, _mm512_set1_ps(q.p[0]));
  const __m512 dy = _mm512_sub_ps(Y, _mm512_set1_ps(q.p[1]));
  const __m512 nx = _mm512_set1_ps(q.n[0]), ny = _mm512_set1_ps(q.n[1]),
               nz = _mm512_set1_ps(q.n[2]);
  const __m512 xy2 = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
  const __m512 nxy = _mm512_add_ps(_mm512_mul_ps(nx, dx), _mm512_mul_ps(ny, dy));
  const __m512 s2 = _mm512_set1_ps(q.s2), eps = _mm512_set1_ps(q.eps);
  uint64_t m = 0;
  for (int z = 0; z < 4; ++z) {
    const __mmask16 box = __mmask16(q.box >> (16 * z));
    if (!box) continue;
    const __m512 dz = _mm512_set1_ps(q.Z[z] - q.p[2]);
    const __m512 d2 = _mm512_add_ps(xy2, _mm512_mul_ps(dz, dz));
    const __m512 s = _mm512_add_ps(nxy, _mm512_mul_ps(nz, dz));
    const __mmask16 in = _mm512_mask_cmp_ps_mask(box, d2, s2, _CMP_LT_OQ);
    m |= uint64_t(_mm512_mask_cmp_ps_mask(in, s, eps, _CMP_GT_OQ)) << (16 * z);
  }
  return m;
}
#elif defined(__AVX2__)
uint64_t brick_node_mask(const BrickQuery& q) {
  // One z-slice of 16 nodes (x fastest) as two halves of 8: y 0-1, then 2-3.
  const __m256 X = _mm256_setr_ps(q.X[0], q.X[1], q.X[2], q.X[3], q.X[0], q.X[1], q.X[2], q.X[3]);
  const __m256 dx = _mm256_sub_ps(X, _mm256_set1_ps(q.p[0]));
  const __m256 nx = _mm256_set1_ps(q.n[0]), ny = _mm256_set1_ps(q.n[1]),
               nz = _mm256_set1_ps(q.n[2]);
  const __m256 s2 = _mm256_set1_ps(q.s2), eps = _mm256_set1_ps(q.eps);
  __m256 xy2[2], nxy[2];
  for (int h = 0; h < 2; ++h) {
    const __m256 Y = _mm256_setr_ps(q.Y[2 * h], q.Y[2 * h], q.Y[2 * h], q.Y[2 * h], q.Y[2 * h + 1],
                                    q.Y[2 * h + 1], q.Y[2 * h + 1], q.Y[2 * h + 1]);
    const __m256 dy = _mm256_sub_ps(Y, _mm256_set1_ps(q.p[1]));
    xy2[h] = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy));
    nxy[h] = _mm256_add_ps(_mm256_mul_ps(nx, dx), _mm256_mul_ps(ny, dy));
  }
  uint64_t m = 0;
  for (int z = 0; z < 4; ++z) {
    if (!((q.box >> (16 * z)) & 0xFFFFu)) continue;
    const __m256 dz = _mm256_set1_ps(q.Z[z] - q.p[2]);
    for (int h = 0; h < 2; ++h) {
      const __m256 d2 = _mm256_add_ps(xy2[h], _mm256_mul_ps(dz, dz));
      const __m256 s = _mm256_add_ps(nxy[h], _mm256_mul_ps(nz, dz));
      const __m256 in =
          _mm256_and_ps(_mm256_cmp_ps(d2, s2, _CMP_LT_OQ), _mm256_cmp_ps(s, eps, _CMP_GT_OQ));
      m |= uint64_t(uint32_t(_mm256_movemask_ps(in))) << (16 * z + 8 * h);
    }
  }
  return m & q.box;
}
#else
uint64_t brick_node_mask(const BrickQuery& q) {
  return brick_node_mask_portable(q);
}
#endif

}  // namespace lmm
