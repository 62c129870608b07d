// Method lmm, rule (2) for a block of up to 16 points: the candidate tests
// (pipeline/candidates.h) and the segment tests V(P, x), as 16-wide Embree
// packets or, for blocks of scattered normals, one Embree stream call (see
// LightMeshMethod::candidates, trace_segments and trace_segments_stream).
#include <algorithm>
#include <bit>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/ray_offset.h"
#include "pipeline/lightmesh_method.h"

#if defined(__AVX512F__)
#include <immintrin.h>
// GCC 12 warns about its own _mm512_undefined_* inside the gather and
// compress intrinsics (GCC bug 105593): not our variables.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#elif defined(__AVX2__)
#include <immintrin.h>
#endif

namespace lmm {

int LightMeshMethod::interpolation_set(const SurfacePoint& sp, glm::ivec3* base, uint64_t* bits,
                                       RayCounters& rc) const {
  int m = 0;
  interpolation_sets(&sp, 1, base, bits, &m, rc);
  return m;
}

void LightMeshMethod::interpolation_sets(const SurfacePoint* sp, int count, glm::ivec3* base,
                                         uint64_t* bits, int* m, RayCounters& rc) const {
  SetCounts sc;
  build_sets(sp, count, base, bits, m, sc);
  rc.segment += sc.traced;
  note_sets(m, count);
}

void LightMeshMethod::note_sets(const int* m, int count, uint32_t lanes) const {
  int n = 0, empty = 0;
  for (int i = 0; i < count; ++i)
    if (lanes >> i & 1) ++n, empty += m[i] == 0;
  sets_.fetch_add(uint64_t(n), std::memory_order_relaxed);
  empty_sets_.fetch_add(uint64_t(empty), std::memory_order_relaxed);
}

void LightMeshMethod::build_sets(const SurfacePoint* sp, int count, glm::ivec3* base,
                                 uint64_t* bits, int* m, SetCounts& counts) const {
  Candidates cd;
  candidates(sp, count, cd);
  std::fill(bits, bits + size_t(count) * words_, 0);
  std::fill(m, m + count, 0);
  std::copy(cd.base, cd.base + count, base);
  count_rays(cd, trace_segments(cd, cd.pass, bits, m), counts);
}

void LightMeshMethod::count_rays(const Candidates& cd, uint64_t rays, SetCounts& counts) const {
  counts.traced += rays;
  if (cd.scattered && streams_) counts.streamed += rays;
}

void LightMeshMethod::candidates(const SurfacePoint* sp, int count, Candidates& cd) const {
  // The points in structure-of-arrays form, padded to 16 lanes (padding
  // fails every test): candidates.h tests them a vector at a time. The
  // portable tests of single points (reflection and refraction hits) run 4
  // lanes wide: they cost per lane, used or not.
  const int lanes_tested = count <= 4 ? 4 : 16;
  const double q2 = (r_ * r_) / (grid_.h * grid_.h);
  CandidateLanes& c = cd.c;
  float *ox = cd.ox, *oy = cd.oy, *oz = cd.oz;
  glm::ivec3* base = cd.base;
  cd.count = count;
  // All 16 lanes are set: the AVX-512 tests read them whatever lanes_tested is.
  for (int i = 0; i < 16; ++i) {
    if (i < count) {
      base[i] = base_of(sp[i].p);
      const glm::vec3 o = offset_origin(sp[i].p, sp[i].ngf, sp[i].scale);
      ox[i] = o.x, oy[i] = o.y, oz[i] = o.z;
      const glm::dvec3 f = (glm::dvec3(sp[i].p) - grid_.origin) / grid_.h - glm::dvec3(base[i]);
      c.fx[i] = f.x, c.fy[i] = f.y, c.fz[i] = f.z;
      c.nx[i] = sp[i].n.x, c.ny[i] = sp[i].n.y, c.nz[i] = sp[i].n.z;
      // Offsets whose nodes lie inside the lattice.
      c.lox[i] = std::max(0, -base[i].x), c.hix[i] = std::min(K_ - 1, grid_.dims.x - 1 - base[i].x);
      c.loy[i] = std::max(0, -base[i].y), c.hiy[i] = std::min(K_ - 1, grid_.dims.y - 1 - base[i].y);
      c.loz[i] = std::max(0, -base[i].z), c.hiz[i] = std::min(K_ - 1, grid_.dims.z - 1 - base[i].z);
    } else {
      c.fx[i] = c.fy[i] = c.fz[i] = c.nx[i] = c.ny[i] = c.nz[i] = 0.0;
      c.lox[i] = c.loy[i] = c.loz[i] = 1.0, c.hix[i] = c.hiy[i] = c.hiz[i] = 0.0;  // empty
      ox[i] = oy[i] = oz[i] = 0.0f;
      base[i] = glm::ivec3(0);
    }
  }

  // Phase 1: for each candidate offset (bit), the points whose set may hold
  // it: inside the sphere, strictly in front, inside the lattice.
  thread_local std::vector<uint16_t> pass;
  pass.resize(offsets_.size());
  candidate_masks(c, lanes_tested, K_, q2, kOnPlane, pass.data());
  cd.pass = pass.data();

  // Blocks whose points all lie on one plane (a ground, a floor) send
  // nearly parallel rays from nearly one point: Embree's coherent mode is
  // faster for those (garden 1024^2, fill 0.440 -> 0.412 s, gazebo 0.109 ->
  // 0.104, park 0.293 -> 0.279: medians of 6 interleaved runs), its
  // incoherent mode for all others (all coherent: garden fill 0.51 s; all
  // points on one non-planar object: 0.49 s).
  bool coherent = count > 1 && planar_.group_of(sp[0].object) >= 0;
  for (int i = 1; i < count && coherent; ++i)
    coherent = planar_.group_of(sp[i].object) == planar_.group_of(sp[0].object);
  cd.coherent = coherent;
  // Blocks whose normals spread by more than about 45 degrees (foliage,
  // edges) send rays from scattered surfaces in scattered directions:
  // Embree's stream call, which regroups them, beats 16-wide packets there
  // (garden), while on smooth curved surfaces (gazebo's columns) packets
  // win. Measured on the bench scenes; see docs/benchmarks.md.
  float spread = 1.0f;
  for (int i = 1; i < count; ++i) spread = std::min(spread, glm::dot(sp[i].n, sp[0].n));
  cd.scattered = !coherent && spread < kScatteredCos;
}

namespace {

// The segment rays waiting for a packet: (point, candidate bit, node) per
// lane; up to 31 (a flush of 16 leaves the overflow at the front).
struct SegmentQueue {
  alignas(64) int point[32], bit[32], nx[32], ny[32], nz[32];
  int lanes = 0;
};

// Where the rays start (per point) and end (node coordinates per axis).
struct SegmentEnds {
  const float *ox, *oy, *oz;
  const float *tx, *ty, *tz;
  float end_tol;  // the segment stops this short of the node
};

// The queue's helpers, portable. Each has an AVX-512 twin below that gives
// the same bits (tests/test_shade_fast.cpp compares the sets they build).
struct PortableLanes {
  // Lanes 0..n-1 of q as rays (lanes n..15 repeat lane 0: Embree asserts on
  // garbage); returns the lanes with a segment to test (a node at the ray
  // origin itself has none and is no member of the set).
  static uint32_t pack(const SegmentQueue& q, int n, const SegmentEnds& e, RTCRay16& rays,
                       int* valid) {
    uint32_t live = 0;
    for (int k = 0; k < 16; ++k) {
      const int j = k < n ? k : 0;
      const int i = q.point[j];
      const float dx = e.tx[q.nx[j]] - e.ox[i], dy = e.ty[q.ny[j]] - e.oy[i],
                  dz = e.tz[q.nz[j]] - e.oz[i];
      const float d = std::sqrt(dx * dx + dy * dy + dz * dz);  // glm::length's order
      rays.org_x[k] = e.ox[i], rays.org_y[k] = e.oy[i], rays.org_z[k] = e.oz[i];
      valid[k] = 0;
      if (k < n && d > 0.0f) {
        rays.dir_x[k] = dx / d, rays.dir_y[k] = dy / d, rays.dir_z[k] = dz / d;
        rays.tfar[k] = std::max(0.0f, d - e.end_tol);
        valid[k] = -1, live |= 1u << k;
      } else if (k < n) {  // a sane direction, masked
        rays.dir_x[k] = 0.0f, rays.dir_y[k] = 0.0f, rays.dir_z[k] = 1.0f, rays.tfar[k] = 0.0f;
      } else {
        rays.dir_x[k] = dx / d, rays.dir_y[k] = dy / d, rays.dir_z[k] = dz / d;
        rays.tfar[k] = std::max(0.0f, d - e.end_tol);
      }
    }
    return live;
  }
  // The live lanes whose segment met nothing (Embree set tfar < 0 for the others).
  static uint32_t unblocked(const RTCRay16& rays, uint32_t live) {
    uint32_t members = 0;
    for (int k = 0; k < 16; ++k)
      if (rays.tfar[k] >= 0.0f) members |= live & (1u << k);
    return members;
  }
  // Moves lanes 16.. to the front.
  static void drop_front(SegmentQueue& q) {
    for (int k = 16; k < q.lanes; ++k)
      q.point[k - 16] = q.point[k], q.bit[k - 16] = q.bit[k], q.nx[k - 16] = q.nx[k],
                  q.ny[k - 16] = q.ny[k], q.nz[k - 16] = q.nz[k];
  }
  // Queues, offset by offset, the points trace[bit] names (ascending),
  // calling flush whenever 16 lanes wait.
  template <class Flush>
  static void queue(const uint16_t* trace, const glm::ivec3* base, int /*count*/,
                    const std::vector<glm::ivec3>& offsets, SegmentQueue& q, Flush&& flush) {
    for (int bit = 0; bit < int(offsets.size()); ++bit) {
      const glm::ivec3 off = offsets[size_t(bit)];
      for (uint32_t pts = trace[size_t(bit)]; pts; pts &= pts - 1) {
        const int i = std::countr_zero(pts), l = q.lanes;
        q.point[l] = i, q.bit[l] = bit;
        q.nx[l] = base[i].x + off.x, q.ny[l] = base[i].y + off.y, q.nz[l] = base[i].z + off.z;
        if (++q.lanes == 16) flush();
      }
    }
  }
};

#if defined(__AVX512F__)
struct Avx512Lanes {
  static uint32_t pack(const SegmentQueue& q, int n, const SegmentEnds& e, RTCRay16& rays,
                       int* valid) {
    // Lanes n..15 gather lane 0's indices, as the portable copy does.
    const __mmask16 used = __mmask16((1u << n) - 1u);
    auto lane = [&](const int* a) {
      return _mm512_mask_mov_epi32(_mm512_set1_epi32(a[0]), used, _mm512_load_si512(a));
    };
    const __m512i P = lane(q.point);
    const __m512 OX = _mm512_i32gather_ps(P, e.ox, 4), OY = _mm512_i32gather_ps(P, e.oy, 4),
                 OZ = _mm512_i32gather_ps(P, e.oz, 4);
    const __m512 DX = _mm512_sub_ps(_mm512_i32gather_ps(lane(q.nx), e.tx, 4), OX);
    const __m512 DY = _mm512_sub_ps(_mm512_i32gather_ps(lane(q.ny), e.ty, 4), OY);
    const __m512 DZ = _mm512_sub_ps(_mm512_i32gather_ps(lane(q.nz), e.tz, 4), OZ);
    const __m512 D = _mm512_sqrt_ps(_mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(DX, DX), _mm512_mul_ps(DY, DY)), _mm512_mul_ps(DZ, DZ)));
    const __mmask16 lm = used & _mm512_cmp_ps_mask(D, _mm512_setzero_ps(), _CMP_GT_OQ);
    const __mmask16 dead = used & __mmask16(~lm);  // get a sane direction, masked
    const __m512 zero = _mm512_setzero_ps();
    _mm512_store_ps(rays.org_x, OX), _mm512_store_ps(rays.org_y, OY);
    _mm512_store_ps(rays.org_z, OZ);
    _mm512_store_ps(rays.dir_x, _mm512_mask_mov_ps(_mm512_div_ps(DX, D), dead, zero));
    _mm512_store_ps(rays.dir_y, _mm512_mask_mov_ps(_mm512_div_ps(DY, D), dead, zero));
    _mm512_store_ps(rays.dir_z,
                    _mm512_mask_mov_ps(_mm512_div_ps(DZ, D), dead, _mm512_set1_ps(1.0f)));
    // max(d - tol, 0) = (d - tol > 0) ? d - tol : 0, as std::max(0.0f, d - tol)
    _mm512_store_ps(rays.tfar, _mm512_mask_mov_ps(
                                   _mm512_max_ps(_mm512_sub_ps(D, _mm512_set1_ps(e.end_tol)), zero),
                                   dead, zero));
    _mm512_store_si512(valid, _mm512_maskz_set1_epi32(lm, -1));
    return lm;
  }
  static uint32_t unblocked(const RTCRay16& rays, uint32_t live) {
    return live & _mm512_cmp_ps_mask(_mm512_load_ps(rays.tfar), _mm512_setzero_ps(), _CMP_GE_OQ);
  }
  static void drop_front(SegmentQueue& q) {
    for (int* a : {q.point, q.bit, q.nx, q.ny, q.nz})
      _mm512_store_si512(a, _mm512_load_si512(a + 16));
  }
  // Each offset's points queued with compress-stores (ascending point order,
  // as the portable loop).
  template <class Flush>
  static void queue(const uint16_t* trace, const glm::ivec3* base, int count,
                    const std::vector<glm::ivec3>& offsets, SegmentQueue& q, Flush&& flush) {
    alignas(64) int bx[16], by[16], bz[16];
    for (int i = 0; i < 16; ++i)
      bx[i] = i < count ? base[i].x : 0, by[i] = i < count ? base[i].y : 0,
      bz[i] = i < count ? base[i].z : 0;
    const __m512i IOTA = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512i BX = _mm512_load_si512(bx), BY = _mm512_load_si512(by),
                  BZ = _mm512_load_si512(bz);
    for (int bit = 0; bit < int(offsets.size()); ++bit) {
      const __mmask16 pm = trace[size_t(bit)];
      if (!pm) continue;
      const glm::ivec3 off = offsets[size_t(bit)];
      const __m512i NX = _mm512_add_epi32(BX, _mm512_set1_epi32(off.x));
      const __m512i NY = _mm512_add_epi32(BY, _mm512_set1_epi32(off.y));
      const __m512i NZ = _mm512_add_epi32(BZ, _mm512_set1_epi32(off.z));
      // Compressed in registers, stored whole: the queue has room (lanes < 16).
      const int l = q.lanes;
      _mm512_storeu_si512(q.point + l, _mm512_maskz_compress_epi32(pm, IOTA));
      _mm512_storeu_si512(q.bit + l, _mm512_set1_epi32(bit));
      _mm512_storeu_si512(q.nx + l, _mm512_maskz_compress_epi32(pm, NX));
      _mm512_storeu_si512(q.ny + l, _mm512_maskz_compress_epi32(pm, NY));
      _mm512_storeu_si512(q.nz + l, _mm512_maskz_compress_epi32(pm, NZ));
      q.lanes += std::popcount(uint32_t(pm));
      if (q.lanes >= 16) flush();
    }
  }
};
using NativeLanes = Avx512Lanes;
#elif defined(__AVX2__)
// AVX2 machines (Zen 3 and older): the packing in two 8-lane halves, with
// the same operations as the portable loop; the queue stays portable (AVX2
// has no compress-store).
struct Avx2Lanes : PortableLanes {
  static uint32_t pack(const SegmentQueue& q, int n, const SegmentEnds& e, RTCRay16& rays,
                       int* valid) {
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    const __m256 tol = _mm256_set1_ps(e.end_tol);
    uint32_t live = 0;
    for (int h = 0; h < 2; ++h) {
      const __m256i at = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
      // Lanes n..15 take lane 0's indices, as the portable copy does.
      const __m256i used = _mm256_cmpgt_epi32(_mm256_set1_epi32(n - 8 * h), at);
      auto lane = [&](const int* a) {
        return _mm256_blendv_epi8(_mm256_set1_epi32(a[0]),
                                  _mm256_load_si256(reinterpret_cast<const __m256i*>(a + 8 * h)),
                                  used);
      };
      const __m256i P = lane(q.point);
      const __m256 OX = _mm256_i32gather_ps(e.ox, P, 4), OY = _mm256_i32gather_ps(e.oy, P, 4),
                   OZ = _mm256_i32gather_ps(e.oz, P, 4);
      const __m256 DX = _mm256_sub_ps(_mm256_i32gather_ps(e.tx, lane(q.nx), 4), OX);
      const __m256 DY = _mm256_sub_ps(_mm256_i32gather_ps(e.ty, lane(q.ny), 4), OY);
      const __m256 DZ = _mm256_sub_ps(_mm256_i32gather_ps(e.tz, lane(q.nz), 4), OZ);
      const __m256 D = _mm256_sqrt_ps(_mm256_add_ps(
          _mm256_add_ps(_mm256_mul_ps(DX, DX), _mm256_mul_ps(DY, DY)), _mm256_mul_ps(DZ, DZ)));
      const __m256 u = _mm256_castsi256_ps(used);
      const __m256 lm = _mm256_and_ps(u, _mm256_cmp_ps(D, zero, _CMP_GT_OQ));
      const __m256 dead = _mm256_andnot_ps(lm, u);  // get a sane direction, masked
      _mm256_store_ps(rays.org_x + 8 * h, OX), _mm256_store_ps(rays.org_y + 8 * h, OY);
      _mm256_store_ps(rays.org_z + 8 * h, OZ);
      _mm256_store_ps(rays.dir_x + 8 * h, _mm256_blendv_ps(_mm256_div_ps(DX, D), zero, dead));
      _mm256_store_ps(rays.dir_y + 8 * h, _mm256_blendv_ps(_mm256_div_ps(DY, D), zero, dead));
      _mm256_store_ps(rays.dir_z + 8 * h, _mm256_blendv_ps(_mm256_div_ps(DZ, D), one, dead));
      // max(d - tol, 0) = (d - tol > 0) ? d - tol : 0, as std::max(0.0f, d - tol)
      _mm256_store_ps(rays.tfar + 8 * h,
                      _mm256_blendv_ps(_mm256_max_ps(_mm256_sub_ps(D, tol), zero), zero, dead));
      _mm256_store_si256(reinterpret_cast<__m256i*>(valid + 8 * h), _mm256_castps_si256(lm));
      live |= uint32_t(_mm256_movemask_ps(lm)) << (8 * h);
    }
    return live;
  }
  static uint32_t unblocked(const RTCRay16& rays, uint32_t live) {
    const __m256 zero = _mm256_setzero_ps();
    const uint32_t lo =
        uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_load_ps(rays.tfar), zero, _CMP_GE_OQ)));
    const uint32_t hi = uint32_t(
        _mm256_movemask_ps(_mm256_cmp_ps(_mm256_load_ps(rays.tfar + 8), zero, _CMP_GE_OQ)));
    return live & (lo | hi << 8);
  }
  static void drop_front(SegmentQueue& q) {
    for (int* a : {q.point, q.bit, q.nx, q.ny, q.nz})
      for (int h = 0; h < 2; ++h)
        _mm256_store_si256(reinterpret_cast<__m256i*>(a + 8 * h),
                           _mm256_load_si256(reinterpret_cast<const __m256i*>(a + 16 + 8 * h)));
  }
};
using NativeLanes = Avx2Lanes;
#else
using NativeLanes = PortableLanes;
#endif

}  // namespace

uint64_t LightMeshMethod::trace_segments(const Candidates& cd, const uint16_t* trace,
                                         uint64_t* bits, int* m) const {
  if (cd.scattered && streams_) return trace_segments_stream(cd, trace, bits, m);
  return portable_segments_ ? trace_segments_with<PortableLanes>(cd, trace, bits, m)
                            : trace_segments_with<NativeLanes>(cd, trace, bits, m);
}

template <class Lanes>
uint64_t LightMeshMethod::trace_segments_with(const Candidates& cd, const uint16_t* trace,
                                              uint64_t* bits, int* m) const {
  // Phase 2: the segment rays, offset by offset (lanes of one packet go from
  // neighbouring points to the same relative node), queued and traced 16 at
  // a time.
  const EmbreeKernel& kernel = tracer_.kernel();
  const SegmentEnds ends{cd.ox,
                         cd.oy,
                         cd.oz,
                         node_x_.data(),
                         node_y_.data(),
                         node_z_.data(),
                         float(kOnPlane * grid_.h)};
  uint64_t tests = 0;
  SegmentQueue q;
  alignas(64) int valid[16];
  alignas(64) RTCRay16 rays;
  for (int k = 0; k < 16; ++k) {  // the fields Embree does not write, once
    rays.tnear[k] = 0.0f, rays.time[k] = 0.0f;
    rays.mask[k] = 0xFFFFFFFFu, rays.flags[k] = 0;
  }
  auto flush = [&] {
    const int n = std::min(q.lanes, 16);
    const uint32_t live = Lanes::pack(q, n, ends, rays, valid);
    if (live) {
      kernel.occluded16(valid, rays, /*see_transparent=*/true, cd.coherent);
      for (uint32_t members = Lanes::unblocked(rays, live); members; members &= members - 1) {
        const int k = std::countr_zero(members);
        const int i = q.point[k], bit = q.bit[k];
        bits[size_t(i) * words_ + (bit >> 6)] |= uint64_t(1) << (bit & 63);
        ++m[i];
      }
    }
    tests += uint64_t(std::popcount(live));
    if (q.lanes > 16) Lanes::drop_front(q);
    q.lanes -= n;
  };
  Lanes::queue(trace, cd.base, cd.count, offsets_, q, flush);
  while (q.lanes) flush();
  return tests;
}

uint64_t LightMeshMethod::trace_segments_stream(const Candidates& cd, const uint16_t* trace,
                                                uint64_t* bits, int* m) const {
  // The packets' rays exactly (the same float operations in the same order:
  // the same bits), in the same order, without the lanes of nodes at the
  // ray origin itself.
  thread_local std::vector<RTCRay> rays;
  thread_local std::vector<uint32_t> who;  // point | bit << 4
  rays.clear(), who.clear();
  const float end_tol = float(kOnPlane * grid_.h);
  for (size_t bit = 0; bit < offsets_.size(); ++bit) {
    const uint32_t pm = trace[bit];
    if (!pm) continue;
    const glm::ivec3 off = offsets_[bit];
    for (uint32_t pts = pm; pts; pts &= pts - 1) {
      const int i = std::countr_zero(pts);
      const glm::ivec3 n = cd.base[i] + off;
      const float dx = node_x_[size_t(n.x)] - cd.ox[i], dy = node_y_[size_t(n.y)] - cd.oy[i],
                  dz = node_z_[size_t(n.z)] - cd.oz[i];
      const float d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (!(d > 0.0f)) continue;
      RTCRay& r = rays.emplace_back();
      r.org_x = cd.ox[i], r.org_y = cd.oy[i], r.org_z = cd.oz[i];
      r.dir_x = dx / d, r.dir_y = dy / d, r.dir_z = dz / d;
      r.tnear = 0.0f, r.tfar = std::max(0.0f, d - end_tol);
      r.time = 0.0f, r.mask = 0xFFFFFFFFu, r.id = 0, r.flags = 0;
      who.push_back(uint32_t(i) | uint32_t(bit) << 4);
    }
  }
  if (rays.empty()) return 0;
  tracer_.kernel().occludedN(rays.data(), rays.size());
  for (size_t k = 0; k < rays.size(); ++k)
    if (rays[k].tfar >= 0.0f) {
      const size_t i = who[k] & 15u, bit = who[k] >> 4;
      bits[i * size_t(words_) + (bit >> 6)] |= uint64_t(1) << (bit & 63);
      ++m[i];
    }
  return rays.size();
}

}  // namespace lmm
