// Rule (2)'s candidate tests (see candidates.h).
#include "pipeline/candidates.h"

#include <algorithm>

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace lmm {

namespace {

template <int L>
void masks_portable(const CandidateLanes& c, int K, double q2, double on_plane, uint16_t* pass) {
  alignas(64) double tz[L], sz[L], tyz[L], syz[L];
  alignas(64) int64_t okz[L], oky[L], ok[L];
  for (int dz = 0; dz < K; ++dz) {
    int64_t any_z = 0;
    for (int i = 0; i < L; ++i) {
      const double e = dz - c.fz[i];
      tz[i] = e * e, sz[i] = c.nz[i] * e;
      okz[i] = (tz[i] < q2) & (dz >= c.loz[i]) & (dz <= c.hiz[i]);
      any_z |= okz[i];
    }
    if (!any_z) continue;  // this layer of the cube misses every sphere
    for (int dy = 0; dy < K; ++dy) {
      int64_t any_y = 0;
      for (int i = 0; i < L; ++i) {
        const double e = dy - c.fy[i];
        tyz[i] = tz[i] + e * e, syz[i] = sz[i] + c.ny[i] * e;
        oky[i] = okz[i] & (tyz[i] < q2) & (dy >= c.loy[i]) & (dy <= c.hiy[i]);
        any_y |= oky[i];
      }
      if (!any_y) continue;
      for (int dx = 0; dx < K; ++dx) {
        uint32_t mask = 0;
        for (int i = 0; i < L; ++i) {
          const double e = dx - c.fx[i];
          ok[i] = oky[i] & !(tyz[i] + e * e >= q2) & !(syz[i] + c.nx[i] * e <= on_plane) &
                  (dx >= c.lox[i]) & (dx <= c.hix[i]);
          mask |= uint32_t(ok[i]) << i;
        }
        pass[dx + K * (dy + K * dz)] = uint16_t(mask);
      }
    }
  }
}

#if defined(__AVX512F__)
// Two 8-lane halves; comparisons give bit masks directly. Unfused multiply
// and add (the build has -ffp-contract=off), as in the portable version.
void masks_avx512(const CandidateLanes& c, int K, double q2, double on_plane, uint16_t* pass) {
  const __m512d Q2 = _mm512_set1_pd(q2), ON = _mm512_set1_pd(on_plane);
  __m512d FX[2], FY[2], FZ[2], NX[2], NY[2], NZ[2], LOX[2], HIX[2], LOY[2], HIY[2], LOZ[2], HIZ[2];
  for (int h = 0; h < 2; ++h) {
    FX[h] = _mm512_load_pd(c.fx + 8 * h), FY[h] = _mm512_load_pd(c.fy + 8 * h);
    FZ[h] = _mm512_load_pd(c.fz + 8 * h), NX[h] = _mm512_load_pd(c.nx + 8 * h);
    NY[h] = _mm512_load_pd(c.ny + 8 * h), NZ[h] = _mm512_load_pd(c.nz + 8 * h);
    LOX[h] = _mm512_load_pd(c.lox + 8 * h), HIX[h] = _mm512_load_pd(c.hix + 8 * h);
    LOY[h] = _mm512_load_pd(c.loy + 8 * h), HIY[h] = _mm512_load_pd(c.hiy + 8 * h);
    LOZ[h] = _mm512_load_pd(c.loz + 8 * h), HIZ[h] = _mm512_load_pd(c.hiz + 8 * h);
  }
  for (int dz = 0; dz < K; ++dz) {
    const __m512d D = _mm512_set1_pd(double(dz));
    __m512d TZ[2], SZ[2];
    __mmask8 okz[2];
    for (int h = 0; h < 2; ++h) {
      const __m512d e = _mm512_sub_pd(D, FZ[h]);
      TZ[h] = _mm512_mul_pd(e, e), SZ[h] = _mm512_mul_pd(NZ[h], e);
      okz[h] = _mm512_cmp_pd_mask(TZ[h], Q2, _CMP_LT_OQ) &
               _mm512_cmp_pd_mask(D, LOZ[h], _CMP_GE_OQ) &
               _mm512_cmp_pd_mask(D, HIZ[h], _CMP_LE_OQ);
    }
    if (!(okz[0] | okz[1])) continue;
    for (int dy = 0; dy < K; ++dy) {
      const __m512d Dy = _mm512_set1_pd(double(dy));
      __m512d TYZ[2], SYZ[2];
      __mmask8 oky[2];
      for (int h = 0; h < 2; ++h) {
        const __m512d e = _mm512_sub_pd(Dy, FY[h]);
        TYZ[h] = _mm512_add_pd(TZ[h], _mm512_mul_pd(e, e));
        SYZ[h] = _mm512_add_pd(SZ[h], _mm512_mul_pd(NY[h], e));
        oky[h] = okz[h] & _mm512_cmp_pd_mask(TYZ[h], Q2, _CMP_LT_OQ) &
                 _mm512_cmp_pd_mask(Dy, LOY[h], _CMP_GE_OQ) &
                 _mm512_cmp_pd_mask(Dy, HIY[h], _CMP_LE_OQ);
      }
      if (!(oky[0] | oky[1])) continue;
      for (int dx = 0; dx < K; ++dx) {
        const __m512d Dx = _mm512_set1_pd(double(dx));
        uint32_t mask = 0;
        for (int h = 0; h < 2; ++h) {
          const __m512d e = _mm512_sub_pd(Dx, FX[h]);
          const __m512d d2 = _mm512_add_pd(TYZ[h], _mm512_mul_pd(e, e));
          const __m512d s = _mm512_add_pd(SYZ[h], _mm512_mul_pd(NX[h], e));
          const __mmask8 ok = oky[h] & _mm512_cmp_pd_mask(d2, Q2, _CMP_NGE_UQ) &
                              _mm512_cmp_pd_mask(s, ON, _CMP_NLE_UQ) &
                              _mm512_cmp_pd_mask(Dx, LOX[h], _CMP_GE_OQ) &
                              _mm512_cmp_pd_mask(Dx, HIX[h], _CMP_LE_OQ);
          mask |= uint32_t(ok) << (8 * h);
        }
        pass[dx + K * (dy + K * dz)] = uint16_t(mask);
      }
    }
  }
}
#elif defined(__AVX2__)
// Four 4-lane quarters (AVX2 machines: Zen 3 and older); the same IEEE
// operations in the same order as the portable loop (-ffp-contract=off),
// comparisons with the same predicates as the AVX-512 version.
void masks_avx2(const CandidateLanes& c, int K, double q2, double on_plane, uint16_t* pass) {
  const __m256d Q2 = _mm256_set1_pd(q2), ON = _mm256_set1_pd(on_plane);
  __m256d FX[4], FY[4], FZ[4], NX[4], NY[4], NZ[4], LOX[4], HIX[4], LOY[4], HIY[4], LOZ[4], HIZ[4];
  for (int h = 0; h < 4; ++h) {
    FX[h] = _mm256_load_pd(c.fx + 4 * h), FY[h] = _mm256_load_pd(c.fy + 4 * h);
    FZ[h] = _mm256_load_pd(c.fz + 4 * h), NX[h] = _mm256_load_pd(c.nx + 4 * h);
    NY[h] = _mm256_load_pd(c.ny + 4 * h), NZ[h] = _mm256_load_pd(c.nz + 4 * h);
    LOX[h] = _mm256_load_pd(c.lox + 4 * h), HIX[h] = _mm256_load_pd(c.hix + 4 * h);
    LOY[h] = _mm256_load_pd(c.loy + 4 * h), HIY[h] = _mm256_load_pd(c.hiy + 4 * h);
    LOZ[h] = _mm256_load_pd(c.loz + 4 * h), HIZ[h] = _mm256_load_pd(c.hiz + 4 * h);
  }
  for (int dz = 0; dz < K; ++dz) {
    const __m256d D = _mm256_set1_pd(double(dz));
    __m256d TZ[4], SZ[4], OKZ[4];
    int any_z = 0;
    for (int h = 0; h < 4; ++h) {
      const __m256d e = _mm256_sub_pd(D, FZ[h]);
      TZ[h] = _mm256_mul_pd(e, e), SZ[h] = _mm256_mul_pd(NZ[h], e);
      OKZ[h] = _mm256_and_pd(
          _mm256_and_pd(_mm256_cmp_pd(TZ[h], Q2, _CMP_LT_OQ), _mm256_cmp_pd(D, LOZ[h], _CMP_GE_OQ)),
          _mm256_cmp_pd(D, HIZ[h], _CMP_LE_OQ));
      any_z |= _mm256_movemask_pd(OKZ[h]);
    }
    if (!any_z) continue;
    for (int dy = 0; dy < K; ++dy) {
      const __m256d Dy = _mm256_set1_pd(double(dy));
      __m256d TYZ[4], SYZ[4], OKY[4];
      int any_y = 0;
      for (int h = 0; h < 4; ++h) {
        const __m256d e = _mm256_sub_pd(Dy, FY[h]);
        TYZ[h] = _mm256_add_pd(TZ[h], _mm256_mul_pd(e, e));
        SYZ[h] = _mm256_add_pd(SZ[h], _mm256_mul_pd(NY[h], e));
        OKY[h] = _mm256_and_pd(_mm256_and_pd(OKZ[h], _mm256_cmp_pd(TYZ[h], Q2, _CMP_LT_OQ)),
                               _mm256_and_pd(_mm256_cmp_pd(Dy, LOY[h], _CMP_GE_OQ),
                                             _mm256_cmp_pd(Dy, HIY[h], _CMP_LE_OQ)));
        any_y |= _mm256_movemask_pd(OKY[h]);
      }
      if (!any_y) continue;
      for (int dx = 0; dx < K; ++dx) {
        const __m256d Dx = _mm256_set1_pd(double(dx));
        uint32_t mask = 0;
        for (int h = 0; h < 4; ++h) {
          const __m256d e = _mm256_sub_pd(Dx, FX[h]);
          const __m256d d2 = _mm256_add_pd(TYZ[h], _mm256_mul_pd(e, e));
          const __m256d s = _mm256_add_pd(SYZ[h], _mm256_mul_pd(NX[h], e));
          const __m256d ok =
              _mm256_and_pd(_mm256_and_pd(OKY[h], _mm256_and_pd(_mm256_cmp_pd(d2, Q2, _CMP_NGE_UQ),
                                                                _mm256_cmp_pd(s, ON, _CMP_NLE_UQ))),
                            _mm256_and_pd(_mm256_cmp_pd(Dx, LOX[h], _CMP_GE_OQ),
                                          _mm256_cmp_pd(Dx, HIX[h], _CMP_LE_OQ)));
          mask |= uint32_t(_mm256_movemask_pd(ok)) << (4 * h);
        }
        pass[dx + K * (dy + K * dz)] = uint16_t(mask);
      }
    }
  }
}
#endif

}  // namespace

void candidate_masks_portable(const CandidateLanes& c, int lanes, int K, double q2, double on_plane,
                              uint16_t* pass) {
  std::fill(pass, pass + K * K * K, uint16_t(0));
  if (lanes <= 4)
    masks_portable<4>(c, K, q2, on_plane, pass);
  else
    masks_portable<16>(c, K, q2, on_plane, pass);
}

void lane_masks_portable(const uint16_t* pass, int cube, int words, uint64_t* out) {
  for (int i = 0; i < 16; ++i)
    for (int w = 0; w < words; ++w) {
      uint64_t m = 0;
      for (int b = 0; b < 64 && w * 64 + b < cube; ++b)
        m |= uint64_t(pass[w * 64 + b] >> i & 1) << b;
      out[i * words + w] = m;
    }
}

void lane_masks(const uint16_t* pass, int cube, int words, uint64_t* out) {
#if defined(__AVX512BW__)
  // 32 entries at a time: one bit test per lane gives its 32 mask bits.
  std::fill(out, out + 16 * words, uint64_t(0));
  for (int at = 0; at < cube; at += 32) {
    const int n = std::min(32, cube - at);
    const __mmask32 valid = n == 32 ? ~__mmask32(0) : (__mmask32(1) << n) - 1;
    const __m512i v = _mm512_maskz_loadu_epi16(valid, pass + at);
    for (int i = 0; i < 16; ++i) {
      const __mmask32 m = _mm512_test_epi16_mask(v, _mm512_set1_epi16(short(1 << i)));
      out[i * words + at / 64] |= uint64_t(m) << (at % 64);
    }
  }
#elif defined(__AVX2__)
  // 32 entries at a time: bit i shifted to each entry's sign, the two halves
  // packed to bytes (signed saturation keeps the sign; the lanes' 128-bit
  // order put back) and their signs gathered.
  std::fill(out, out + 16 * words, uint64_t(0));
  alignas(32) uint16_t buf[32];
  for (int at = 0; at < cube; at += 32) {
    const int n = std::min(32, cube - at);
    std::fill(buf + n, buf + 32, uint16_t(0));
    std::copy(pass + at, pass + at + n, buf);
    const __m256i lo = _mm256_load_si256(reinterpret_cast<const __m256i*>(buf));
    const __m256i hi = _mm256_load_si256(reinterpret_cast<const __m256i*>(buf + 16));
    for (int i = 0; i < 16; ++i) {
      const __m128i shift = _mm_cvtsi32_si128(15 - i);
      const __m256i b =
          _mm256_packs_epi16(_mm256_sll_epi16(lo, shift), _mm256_sll_epi16(hi, shift));
      const uint32_t m = uint32_t(_mm256_movemask_epi8(_mm256_permute4x64_epi64(b, 0xD8)));
      out[i * words + at / 64] |= uint64_t(m) << (at % 64);
    }
  }
#else
  lane_masks_portable(pass, cube, words, out);
#endif
}

void candidate_masks(const CandidateLanes& c, int lanes, int K, double q2, double on_plane,
                     uint16_t* pass) {
#if defined(__AVX512F__)
  // All 16 lanes even for one point: measured no slower than the portable
  // 4-lane loop there (garden 1024² shade 0.19 s against 0.20 s).
  (void)lanes;
  std::fill(pass, pass + K * K * K, uint16_t(0));
  masks_avx512(c, K, q2, on_plane, pass);
#elif defined(__AVX2__)
  // All 16 lanes for more than 4 points; 4 and fewer (reflection and
  // refraction hits) take the portable 4-lane loop, as cheap for them.
  if (lanes <= 4) {
    candidate_masks_portable(c, lanes, K, q2, on_plane, pass);
    return;
  }
  std::fill(pass, pass + K * K * K, uint16_t(0));
  masks_avx2(c, K, q2, on_plane, pass);
#else
  candidate_masks_portable(c, lanes, K, q2, on_plane, pass);
#endif
}

}  // namespace lmm
