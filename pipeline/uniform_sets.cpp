// Method lmm, stage lightmesh.fill: the sets of a block's points, rule (2)
// with one exact shortcut. Formula (3) is the mean of the set's node values;
// where every candidate node of P (within r, in front, in the lattice: a
// superset of the set) holds the same value v, 0 or 1, for every light P
// needs, that mean is v for any non-empty set. Such a point needs one
// segment test that finds a member (else it is tested in full: an empty
// set means a shadow ray), and its stored set is all its candidates; the
// sums over either set are m/m = 1 or 0/m = 0 exactly, so the image is the
// same bit for bit. The candidates' nodes are computed here, as the rule
// needs them, in one batch per block and light (thread-safe modules only:
// a serial, GPU one gets all nodes in one batch after the stage, so the rule
// finds nothing known and stays idle); that costs a few node queries more,
// the nodes of candidates whose segment is blocked.
#include <algorithm>
#include <bit>
#include <cmath>

#include "pipeline/lightmesh_method.h"
#include "pipeline/set_sums.h"

namespace lmm {

void LightMeshMethod::candidate_bits(const Candidates& cd, uint64_t* cbits, int* cm) const {
  const size_t W = size_t(words_);
  std::fill(cbits, cbits + size_t(cd.count) * W, 0);
  for (size_t bit = 0; bit < offsets_.size(); ++bit)
    for (uint32_t p = cd.pass[bit]; p; p &= p - 1)
      cbits[size_t(std::countr_zero(p)) * W + (bit >> 6)] |= uint64_t(1) << (bit & 63);
  for (int i = 0; i < cd.count; ++i) {
    cm[i] = 0;
    for (size_t w = 0; w < W; ++w) cm[i] += std::popcount(cbits[size_t(i) * W + w]);
  }
}

uint32_t LightMeshMethod::uniform_lanes(const Candidates& cd, const uint64_t* cbits, const int* cm,
                                        const uint8_t* needs) const {
  const size_t nl = scene_.lights.size(), W = size_t(words_);
  glm::ivec3 gbase[16];
  int group[16];
  const int ng = base_groups(cd.base, cm, cd.count, gbase, group);
  uint32_t lanes = 0;
  for (int i = 0; i < cd.count; ++i)
    if (cm[i]) lanes |= 1u << i;
  // A serial module (a GPU one) computes nodes in one large batch after the
  // stage: none is known here, and small batches would cost it a pass each.
  const bool lazy = module_.thread_safe();
  CubeCache& cache = CubeCache::local(id_, words_);
  const glm::ivec3* offsets = offsets_.data();
  thread_local std::vector<uint64_t> uni_v;
  uni_v.resize(size_t(ng) * W);
  uint64_t* uni = uni_v.data();
  thread_local std::vector<glm::ivec3> missing;
  for (size_t l = 0; l < nl && lanes; ++l) {
    const NodeStore& store = *stores_[l];
    uint32_t want = 0;  // the lanes still in play that need light l
    for (uint32_t b = lanes; b; b &= b - 1)
      if (needs[size_t(std::countr_zero(b)) * nl + l]) want |= b & -b;
    if (!want) continue;
    // Per base, the union of its lanes' candidates; the nodes no thread
    // has computed yet are computed here (claimed first: a node another
    // thread claimed stays unknown, and its lanes are tested in full).
    std::fill(uni, uni + size_t(ng) * W, 0);
    for (uint32_t b = want; b; b &= b - 1) {
      const int i = std::countr_zero(b);
      for (size_t w = 0; w < W; ++w) uni[size_t(group[i]) * W + w] |= cbits[size_t(i) * W + w];
    }
    missing.clear();
    // Entries are fetched and used one at a time: another base may map to
    // the same slot.
    for (int pass = 0; pass < (lazy ? 2 : 1); ++pass) {
      for (int g = 0; g < ng; ++g) {
        const CubeCache::Entry e = cache.get(int(l), gbase[g]);
        for (size_t w = 0; w < W; ++w)
          for (uint64_t u = uni[size_t(g) * W + w] & ~e.known[w]; u; u &= u - 1) {
            const size_t bit = w * 64 + size_t(std::countr_zero(u));
            const glm::ivec3 node = gbase[g] + offsets[bit];
            const uint16_t st = store.state(node);
            if (NodeStore::known(st))
              note_node(e, bit, store, st);
            else if (pass == 0 && lazy && stores_[l]->claim(node))
              missing.push_back(node);
          }
      }
      if (missing.empty()) break;
      compute_nodes(int(l), missing);
      missing.clear();
    }
    for (int g = 0; g < ng; ++g) {
      const CubeCache::Entry e = cache.get(int(l), gbase[g]);
      for (uint32_t b = want; b; b &= b - 1) {
        const int i = std::countr_zero(b);
        if (group[i] != g) continue;
        const uint64_t* cb = cbits + size_t(i) * W;
        uint64_t unknown = 0, not_one = 0, not_zero = 0;
        for (size_t w = 0; w < W; ++w) {
          unknown |= cb[w] & ~e.known[w];
          not_one |= cb[w] & ~e.ones[w], not_zero |= cb[w] & (e.ones[w] | e.other[w]);
        }
        if (unknown || (not_one && not_zero)) lanes &= ~(1u << i);
      }
    }
  }
  return lanes;
}

void LightMeshMethod::fill_sets(const SurfacePoint* sp, int count, const uint8_t* needs,
                                glm::ivec3* base, uint64_t* bits, int* m, SetCounts& counts) const {
  const size_t W = size_t(words_), cube = offsets_.size();
  Candidates cd;
  candidates(sp, count, cd);
  std::copy(cd.base, cd.base + count, base);
  thread_local std::vector<uint64_t> cbits_v;
  thread_local std::vector<uint16_t> trace_v;
  cbits_v.resize(16 * W);
  trace_v.resize(cube);
  uint64_t* cbits = cbits_v.data();
  uint16_t* trace = trace_v.data();
  int cm[16];
  candidate_bits(cd, cbits, cm);
  const uint32_t uni = shortcuts_.one_value ? uniform_lanes(cd, cbits, cm, needs) : 0;
  for (size_t bit = 0; bit < cube; ++bit) trace[bit] = uint16_t(cd.pass[bit] & ~uni);
  // One member proves a set non-empty. The node nearest P + n h / 2 is
  // the likeliest to be in sight (it faces P and is close); where it is no
  // candidate, the first candidate.
  int proof[16];
  for (uint32_t b = uni; b; b &= b - 1) {
    const int i = std::countr_zero(b);
    int o[3];
    const double t[3] = {cd.c.fx[i] + 0.5 * cd.c.nx[i], cd.c.fy[i] + 0.5 * cd.c.ny[i],
                         cd.c.fz[i] + 0.5 * cd.c.nz[i]};
    for (int a = 0; a < 3; ++a) o[a] = std::clamp(int(std::lround(t[a])), 0, K_ - 1);
    int bit = o[0] + K_ * (o[1] + K_ * o[2]);
    const uint64_t* cb = cbits + size_t(i) * W;
    if (!((cb[bit >> 6] >> (bit & 63)) & 1)) {
      size_t w = 0;
      while (!cb[w]) ++w;  // cm[i] > 0
      bit = int(w * 64) + std::countr_zero(cb[w]);
    }
    proof[i] = bit;
    trace[bit] |= uint16_t(1u << i);
  }
  std::fill(bits, bits + size_t(count) * W, 0);
  std::fill(m, m + count, 0);
  uint64_t traced = trace_segments(cd, trace, bits, m);
  uint32_t failed = 0;
  for (uint32_t b = uni; b; b &= b - 1) {
    const int i = std::countr_zero(b);
    if (!m[i]) {
      failed |= 1u << i;
      continue;
    }
    std::copy(cbits + size_t(i) * W, cbits + size_t(i + 1) * W, bits + size_t(i) * W);
    m[i] = cm[i];
    counts.uniform += uint64_t(cm[i] - 1);
  }
  counts.proofs_failed += uint64_t(std::popcount(failed));
  if (failed) {  // the proof's node is hidden: rule (2) in full for these
    for (size_t bit = 0; bit < cube; ++bit) trace[bit] = uint16_t(cd.pass[bit] & failed);
    for (uint32_t b = failed; b; b &= b - 1) {
      const int i = std::countr_zero(b);
      trace[proof[i]] &= uint16_t(~(1u << i));
    }
    traced += trace_segments(cd, trace, bits, m);
  }
  counts.traced += traced;
  if (cd.scattered && shortcuts_.streams) counts.streamed += traced;
  for (int i = 0; i < count; ++i) counts.asked += uint64_t(cm[i]);
}

}  // namespace lmm
