// Method lmm, stage shade: formula (3) for a whole 4x4 pixel block of primary
// hits from the sets the fill stage stored (see LightMeshMethod::primary_block).
#include <algorithm>
#include <bit>
#include <cmath>
#include <optional>

#include "pipeline/lightmesh_method.h"
#include "pipeline/set_sums.h"

#if defined(__AVX512F__)
#include <immintrin.h>
// GCC 12 warns about its own _mm512_undefined_* inside the intrinsics (GCC
// bug 105593): not our variables.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace lmm {

namespace {

// The vector sums of two-word sets need these (-march=native on Zen 4/5,
// Ice Lake and later); other builds keep the loops.
#if LMM_SETS2
#define LMM_SETS2 1
#else
#define LMM_SETS2 0
#endif

#if LMM_SETS2
// The 16 sets of a block at r/h < 2.5 (cubes of 125 nodes, two words a set)
// in four registers of four sets each: per-lane popcounts and tests as a few
// vector instructions instead of a loop over the lanes.
struct Sets2 {
  __m512i z[4];
  explicit Sets2(const uint64_t* masks) {
    for (int j = 0; j < 4; ++j) z[j] = _mm512_loadu_si512(masks + 8 * j);
  }
  static __m512i pattern(const uint64_t* p) {
    return _mm512_broadcast_i64x2(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  }
  // Per lane, popcount(set & p) over its two words: 16 int32.
  __m512i counts(const uint64_t* p) const {
    const __m512i P = pattern(p);
    __m512i s[4];
    for (int j = 0; j < 4; ++j) {
      const __m512i c = _mm512_popcnt_epi64(_mm512_and_si512(z[j], P));
      s[j] = _mm512_add_epi64(c, _mm512_shuffle_epi32(c, _MM_PERM_BADC));  // word 0 + word 1
    }
    const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
    const __m256i lo = _mm512_cvtepi64_epi32(_mm512_permutex2var_epi64(s[0], even, s[1]));
    const __m256i hi = _mm512_cvtepi64_epi32(_mm512_permutex2var_epi64(s[2], even, s[3]));
    return _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1);
  }
  // The lanes whose set has a bit of p.
  unsigned meets(const uint64_t* p) const {
    const __m512i P = pattern(p);
    unsigned r = 0;
    for (int j = 0; j < 4; ++j) {
      const unsigned q = _mm512_test_epi64_mask(z[j], P);
      r |= _pext_u32(q | (q >> 1), 0x55) << (4 * j);
    }
    return r;
  }
  // The union of the sets of lanes ln.
  void union_of(unsigned ln, uint64_t* out) const {
    __m512i u = _mm512_setzero_si512();
    for (int j = 0; j < 4; ++j)
      u = _mm512_or_si512(
          u, _mm512_maskz_mov_epi64(__mmask8(_pdep_u32((ln >> (4 * j)) & 0xFu, 0x55u) * 3u), z[j]));
    const __m256i a = _mm256_or_si256(_mm512_castsi512_si256(u), _mm512_extracti64x4_epi64(u, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                     _mm_or_si128(_mm256_castsi256_si128(a), _mm256_extracti128_si256(a, 1)));
  }
};
#endif

}  // namespace

bool LightMeshMethod::primary_block(const BlockPoints& pts, size_t slot0, const uint16_t* need,
                                    float* S) const {
  // The mask loops unrolled for the set sizes of the usual radii (r/h up to
  // 3.5: cubes of up to 512 nodes); larger ones take the general path.
  switch (words_) {
    case 1:
      return primary_block_w<1>(pts, slot0, need, S);
    case 2:
      return primary_block_w<2>(pts, slot0, need, S);
    case 4:
      return primary_block_w<4>(pts, slot0, need, S);
    case 6:
      return primary_block_w<6>(pts, slot0, need, S);
    case 8:
      return primary_block_w<8>(pts, slot0, need, S);
    default:
      return false;
  }
}

template <int W>
bool LightMeshMethod::primary_block_w(const BlockPoints& pts, size_t slot0, const uint16_t* need,
                                      float* S) const {
  const size_t nl = scene_.lights.size();
  unsigned lanes = 0;
  for (size_t l = 0; l < nl; ++l) lanes |= need[l];
  if (!lanes) return true;
  if (slot0 + 16 > mask_valid_.size()) return false;
  // base_of for the 16 lanes (the same operations).
  alignas(64) int bx[16], by[16], bz[16];
  const double r = r_, h = grid_.h;
  auto axis = [r, h](const float* p, double origin, int* b) {
#if defined(__AVX512F__)
    // The compiler keeps this loop scalar (48 divisions a block): by hand.
    for (int half = 0; half < 16; half += 8) {
      const __m512d x = _mm512_cvtps_pd(_mm256_loadu_ps(p + half));
      const __m512d q =
          _mm512_div_pd(_mm512_sub_pd(_mm512_sub_pd(x, _mm512_set1_pd(r)), _mm512_set1_pd(origin)),
                        _mm512_set1_pd(h));
      const __m512d c = _mm512_roundscale_pd(q, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(b + half), _mm512_cvttpd_epi32(c));
    }
#else
    for (int k = 0; k < 16; ++k) b[k] = int(std::ceil((double(p[k]) - r - origin) / h));
#endif
  };
  axis(pts.px, grid_.origin.x, bx), axis(pts.py, grid_.origin.y, by);
  axis(pts.pz, grid_.origin.z, bz);
  // The block's sets: its 16 slots' masks follow each other.
  const uint64_t* masks = &masks_[slot0 * W];
  alignas(64) float m[16];
#if LMM_SETS2
  std::optional<Sets2> sets;
  if constexpr (W == 2) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&mask_valid_[slot0]));
    if (lanes & ~unsigned(_mm_test_epi8_mask(v, v))) return false;
    sets.emplace(masks);
    static constexpr uint64_t all[2] = {~uint64_t(0), ~uint64_t(0)};
    const __m512i cnt = sets->counts(all);
    // An empty set: formula (1), a shadow ray.
    if (lanes & _mm512_cmpeq_epi32_mask(cnt, _mm512_setzero_si512())) return false;
    _mm512_store_ps(m, _mm512_cvtepi32_ps(cnt));
  } else
#endif
    for (unsigned b = lanes; b; b &= b - 1) {
      const int k = std::countr_zero(b);
      if (!mask_valid_[slot0 + size_t(k)]) return false;
      int count = 0;
      for (int w = 0; w < W; ++w) count += std::popcount(masks[k * W + w]);
      if (!count) return false;  // formula (1): a shadow ray
      m[k] = float(count);
    }
  // The lanes by base (a block's points mostly share their candidate cube).
  int ng = 0;
  glm::ivec3 gbase[16];
  unsigned glanes[16];
  for (unsigned rest = lanes; rest;) {
    const int k = std::countr_zero(rest);
    unsigned same = 0;
#if defined(__AVX512F__)
    same = _mm512_mask_cmpeq_epi32_mask(
        _mm512_mask_cmpeq_epi32_mask(
            _mm512_cmpeq_epi32_mask(_mm512_load_si512(bx), _mm512_set1_epi32(bx[k])),
            _mm512_load_si512(by), _mm512_set1_epi32(by[k])),
        _mm512_load_si512(bz), _mm512_set1_epi32(bz[k]));
#else
    for (int j = 0; j < 16; ++j)
      same |= unsigned(bx[j] == bx[k] && by[j] == by[k] && bz[j] == bz[k]) << j;
#endif
    same &= rest;
    gbase[ng] = glm::ivec3(bx[k], by[k], bz[k]), glanes[ng++] = same;
    rest &= ~same;
  }
  CubeCache& cache = CubeCache::local(id_, words_);
  const glm::ivec3* offsets = offsets_.data();
  for (size_t l = 0; l < nl; ++l) {
    if (!need[l]) continue;
    const NodeStore& store = *stores_[l];
    alignas(64) float num[16], den[16];
    for (int k = 0; k < 16; ++k) num[k] = 0.0f, den[k] = 1.0f;
    for (int g = 0; g < ng; ++g) {
      const unsigned ln = glanes[g] & need[l];
      if (!ln) continue;
      const glm::ivec3 base = gbase[g];
      const CubeCache::Entry e = cache.get(int(l), base);
      uint64_t uni[W] = {};
#if LMM_SETS2
      if constexpr (W == 2)
        sets->union_of(ln, uni);
      else
#endif
        for (unsigned b = ln; b; b &= b - 1)
          for (int w = 0; w < W; ++w) uni[w] |= masks[std::countr_zero(b) * W + w];
      uint64_t unknown = 0;
      for (int w = 0; w < W; ++w) unknown |= uni[w] & ~e.known[w];
      if (unknown)  // nodes this thread has not seen in this cube: the store
        for (int w = 0; w < W; ++w)
          for (uint64_t u = uni[w] & ~e.known[w]; u; u &= u - 1) {
            const size_t bit = size_t(w) * 64 + size_t(std::countr_zero(u));
            const uint16_t st = store.state(base + offsets[bit]);
            if (!NodeStore::known(st)) return false;  // lazily, by the general path
            note_node(e, bit, store, st);
          }
      uint64_t on[W], ot[W];
      for (int w = 0; w < W; ++w) on[w] = e.ones[w], ot[w] = e.other[w];
#if LMM_SETS2
      if constexpr (W == 2) {
        const __m512 lit = _mm512_cvtepi32_ps(sets->counts(on));
        _mm512_store_ps(num, _mm512_mask_mov_ps(_mm512_load_ps(num), __mmask16(ln), lit));
        _mm512_store_ps(den,
                        _mm512_mask_mov_ps(_mm512_load_ps(den), __mmask16(ln), _mm512_load_ps(m)));
        for (unsigned b = ln & sets->meets(ot); b; b &= b - 1) {
          const int k = std::countr_zero(b);
          num[k] = mixed_sum(masks + k * W, on, ot, W, store, base, offsets);
        }
        continue;
      }
#endif
      for (unsigned b = ln; b; b &= b - 1) {
        const int k = std::countr_zero(b);
        num[k] = set_sum(masks + k * W, on, ot, W, store, base, offsets);
        den[k] = m[k];
      }
    }
    for (int k = 0; k < 16; ++k) S[l * 16 + size_t(k)] = num[k] / den[k];
  }
  return true;
}

}  // namespace lmm
