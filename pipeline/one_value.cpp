// Method lmm, the one-value rule for the sets of primary hits, in stage
// lightmesh.fill and for those built on the spot (anti-aliasing sub-samples,
// pipeline/antialias.h): formula (3) is a mean, so
// where every candidate node of P (pipeline/candidates.h: inside the sphere,
// in front, inside the lattice) holds exactly 0, or exactly 1, for a light,
// S_l is that value for any non-empty subset of them. One segment test that
// finds a member settles P for every light it needs: the set is not built
// (the fill stage stores the set of that one node, whose mean is the same).
// Exact, the same bits as the full set (m/m = 1 and 0/m = 0 in floating
// point); points with fractional node values (glass, a module's soft values)
// or mixed ones, and points whose probe is blocked, get the full set.
// Costs: the candidate nodes' values, members or not, computed here lazily
// (in the fill stage a few at a time instead of in its large batches: used
// there only with a thread-safe module and a render not shared among
// processes), and one probe ray per point. Not used for reflection and
// refraction hits, where it measured no faster (docs/benchmarks.md).
// Deterministic: a node's value does not depend on the batch it was computed
// in (tests/test_modules.cpp), and the probe depends on P alone.
#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>

#include "pipeline/lightmesh_method.h"

namespace lmm {

uint32_t LightMeshMethod::one_value_sets(const SurfacePoint* sp, int count, const uint8_t* need,
                                         float* S, glm::ivec3* base, uint64_t* bits, int* m,
                                         SetCounts& counts) const {
  const size_t nl = scene_.lights.size();
  const size_t cube = offsets_.size();
  Candidates cd;
  candidates(sp, count, cd);
  std::copy(cd.base, cd.base + count, base);
  std::fill(bits, bits + size_t(count) * words_, 0);
  std::fill(m, m + count, 0);
  thread_local std::vector<uint16_t> trace;
  // The full sets of the lanes in `lanes`, the probed bits left out (blocked).
  auto full_sets = [&](uint32_t lanes) {
    if (!lanes) return;
    for (size_t bit = 0; bit < cube; ++bit)
      trace[bit] = uint16_t(cd.pass[bit] & lanes & ~uint32_t(trace[bit]));
    count_rays(cd, trace_segments(cd, trace.data(), bits, m), counts);
    note_sets(m, count, lanes);
  };
  trace.assign(cube, 0);
  const uint16_t* pass = cd.pass;
  // Lanes that may still be settled: at least one candidate, some light needed.
  uint32_t live = 0;
  uint16_t any_candidate = 0;
  for (size_t bit = 0; bit < cube; ++bit) any_candidate |= pass[bit];
  for (int i = 0; i < count; ++i)
    if ((any_candidate >> i & 1) &&
        std::any_of(&need[size_t(i) * nl], &need[size_t(i + 1) * nl], [](uint8_t v) { return v; }))
      live |= 1u << i;
  const uint32_t all = (1u << count) - 1;  // count <= 16
  if (!live) {
    full_sets(all);
    return 0;
  }
  // Per lane, its candidates as a mask over the cube (the sets' bit order);
  // lanes that share a base share a cube, and its cache entry per light.
  const size_t W = size_t(words_);
  thread_local std::vector<uint64_t> cand, want, known, ones, other;
  cand.resize(16 * W);
  lane_masks(pass, int(cube), int(W), cand.data());
  int group[16], has[16];
  glm::ivec3 gbase[16];
  for (int i = 0; i < count; ++i) has[i] = live >> i & 1;
  const int ng = base_groups(cd.base, has, count, gbase, group);
  want.resize(size_t(ng) * W), known.resize(size_t(ng) * W);
  ones.resize(size_t(ng) * W), other.resize(size_t(ng) * W);
  CubeCache& cache = CubeCache::local(id_, words_);
  // code[i * nl + l]: NodeStore::kOne or kZero, the value of all of lane i's
  // candidates for light l.
  thread_local std::vector<uint16_t> code;
  code.assign(16 * nl, NodeStore::kUnknown);
  for (size_t l = 0; l < nl && live; ++l) {
    uint32_t lanes = 0;
    for (uint32_t b = live; b; b &= b - 1)
      if (need[size_t(std::countr_zero(b)) * nl + l]) lanes |= b & (~b + 1);
    if (!lanes) continue;
    // Per group, the union of its lanes' candidates; their values.
    std::fill(want.begin(), want.end(), 0);
    for (uint32_t b = lanes; b; b &= b - 1) {
      const int i = std::countr_zero(b);
      for (size_t w = 0; w < W; ++w) want[size_t(group[i]) * W + w] |= cand[size_t(i) * W + w];
    }
    cube_values(int(l), gbase, ng, want.data(), cache, known.data(), ones.data(), other.data());
    for (uint32_t b = lanes; b; b &= b - 1) {
      const int i = std::countr_zero(b);
      const size_t g = size_t(group[i]);
      bool all_one = true, all_zero = true;
      for (size_t w = 0; w < W; ++w) {
        const uint64_t c = cand[size_t(i) * W + w];
        if (c & ~known[g * W + w]) all_one = all_zero = false;  // not computed: no rule
        all_one &= (c & ~ones[g * W + w]) == 0;
        all_zero &= (c & (ones[g * W + w] | other[g * W + w])) == 0;
      }
      if (all_one || all_zero)
        code[size_t(i) * nl + l] = all_one ? NodeStore::kOne : NodeStore::kZero;
      else
        live &= ~(1u << i);
    }
  }
  if (!live) {
    full_sets(all);
    return 0;
  }
  // Each live lane's probe: the node nearest to P + n h / 2 when it is a
  // candidate (short, in front: the likeliest member), else the lane's
  // first candidate.
  const CandidateLanes& c = cd.c;
  for (uint32_t b = live; b; b &= b - 1) {
    const int i = std::countr_zero(b);
    const int dx = int(std::lround(c.fx[i] + 0.5 * c.nx[i]));
    const int dy = int(std::lround(c.fy[i] + 0.5 * c.ny[i]));
    const int dz = int(std::lround(c.fz[i] + 0.5 * c.nz[i]));
    int probe = -1;
    if (dx >= 0 && dx < K_ && dy >= 0 && dy < K_ && dz >= 0 && dz < K_ &&
        (pass[size_t(dx + K_ * (dy + K_ * dz))] >> i & 1))
      probe = dx + K_ * (dy + K_ * dz);
    for (size_t w = 0; probe < 0; ++w)  // a live lane has a candidate
      if (cand[size_t(i) * W + w]) probe = int(w * 64) + std::countr_zero(cand[size_t(i) * W + w]);
    trace[size_t(probe)] |= uint16_t(1u << i);
  }
  count_rays(cd, trace_segments(cd, trace.data(), bits, m), counts);
  uint32_t settled = 0;
  for (uint32_t b = live; b; b &= b - 1) {
    const int i = std::countr_zero(b);
    if (!m[i]) continue;
    settled |= 1u << i;
    for (size_t w = 0; w < W; ++w)
      counts.skipped += uint64_t(std::popcount(cand[size_t(i) * W + w]));
    --counts.skipped;  // the probe
    if (!S) continue;  // the probe's set of one: its mean is S too
    m[i] = 0;          // S is known: no mean to take
    std::fill(&bits[size_t(i) * words_], &bits[size_t(i + 1) * words_], 0);
    for (size_t l = 0; l < nl; ++l)
      if (need[size_t(i) * nl + l])
        S[size_t(i) * nl + l] = code[size_t(i) * nl + l] == NodeStore::kOne ? 1.0f : 0.0f;
  }
  const int n = std::popcount(settled);
  sets_.fetch_add(uint64_t(n), std::memory_order_relaxed);
  one_value_sets_.fetch_add(uint64_t(n), std::memory_order_relaxed);
  // The others, their probes (blocked) left out.
  for (size_t bit = 0; bit < cube; ++bit) trace[bit] &= uint16_t(~settled);
  full_sets(all & ~settled);
  return settled;
}

}  // namespace lmm
