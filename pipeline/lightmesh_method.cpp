// Method lmm: interpolation sets, the lightmesh.fill stage and the light-mesh
// S_l (see lightmesh_method.h).
#include "pipeline/lightmesh_method.h"

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>
#include <tuple>

#include "core/ray_offset.h"
#include "pipeline/candidates.h"
#include "pipeline/cube_cache.h"
#include "pipeline/set_sums.h"
#include "pipeline/tiles.h"

namespace lmm {

namespace {

constexpr size_t kBatch = 4096;

}  // namespace

LightMeshGrid lightmesh_grid_for(const Scene& scene, double h, double r, const std::string& what,
                                 double shown, const std::string& origin_what) {
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (const Object& o : scene.objects) {
    if (scene.materials[o.material].kd == glm::vec3(0.0f)) continue;  // never needs S_l
    for (const glm::vec3& p : o.positions)
      lo = glm::min(lo, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
  }
  if (!(lo.x <= hi.x)) lo = hi = glm::dvec3(0.0);  // nothing is shaded with a light term
  return LightMeshGrid::make(lo, hi, h, r, scene.render.lightmesh.origin, what.c_str(), shown,
                             origin_what.c_str());
}

LightMeshMethod::LightMeshMethod(const Scene& scene, const Tracer& tracer, VisibilityModule& module,
                                 const LightMeshGrid& grid, double r_over_h, bool secondary)
    : scene_(scene),
      tracer_(tracer),
      module_(module),
      grid_(grid),
      r_(r_over_h * grid.h),
      secondary_(secondary),
      K_(int(std::floor(2.0 * r_over_h)) + 1),
      words_((K_ * K_ * K_ + 63) / 64),
      host_transparency_(!module.handles_transparency() && scene.has_transparency()),
      planar_(scene),
      id_(next_id_.fetch_add(1) + 1) {
  for (size_t l = 0; l < scene.lights.size(); ++l)
    stores_.push_back(std::make_unique<NodeStore>(grid.dims));
  for (int bit = 0; bit < K_ * K_ * K_; ++bit)
    offsets_.push_back({bit % K_, (bit / K_) % K_, bit / (K_ * K_)});
  // Node coordinates as float, axis by axis: the same values as
  // glm::vec3(grid.position(n)), without the double arithmetic per ray.
  for (int i = 0; i < grid.dims.x; ++i)
    node_x_.push_back(float(grid.origin.x + grid.h * double(i)));
  for (int i = 0; i < grid.dims.y; ++i)
    node_y_.push_back(float(grid.origin.y + grid.h * double(i)));
  for (int i = 0; i < grid.dims.z; ++i)
    node_z_.push_back(float(grid.origin.z + grid.h * double(i)));
}

glm::ivec3 LightMeshMethod::base_of(glm::vec3 p) const {
  glm::ivec3 b;
  for (int a = 0; a < 3; ++a)
    b[a] = int(std::ceil((double(p[a]) - r_ - grid_.origin[a]) / grid_.h));
  return b;
}

glm::ivec3 LightMeshMethod::node_of(glm::ivec3 base, int bit) const {
  return base + offsets_[bit];
}

void LightMeshMethod::compute_nodes(int l, const std::vector<glm::ivec3>& nodes) const {
  if (nodes.empty()) return;
  std::vector<glm::vec3> pts(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) pts[i] = node_position(nodes[i]);
  std::vector<float> vis(nodes.size());
  module_.query(uint32_t(l), pts.data(), pts.size(), vis.data(), nodes.data());
  const glm::vec3 L = scene_.lights[l].position;
  for (size_t i = 0; i < nodes.size(); ++i) {
    float v = std::clamp(vis[i], 0.0f, 1.0f);
    if (!(vis[i] == vis[i])) v = 0.0f;  // a NaN from a module counts as blocked
    if (host_transparency_ && v > 0.0f) v *= tracer_.kernel().transparent_transmittance(pts[i], L);
    stores_[l]->set(nodes[i], v);
  }
  node_queries_.fetch_add(nodes.size(), std::memory_order_relaxed);
}

int LightMeshMethod::base_groups(const glm::ivec3* base, const int* m, int count, glm::ivec3* gbase,
                                 int* group) {
  int ng = 0;
  for (int i = 0; i < count; ++i) {
    if (!m[i]) continue;
    int g = 0;
    while (g < ng && gbase[g] != base[i]) ++g;
    if (g == ng) gbase[ng++] = base[i];
    group[i] = g;
  }
  return ng;
}

template <class Fn>
void LightMeshMethod::for_each_block_node(const glm::ivec3* base, const uint64_t* bits,
                                          const int* m, const uint8_t* need, size_t need_stride,
                                          int count, Fn&& fn) const {
  // Points with the same base (most of a block's) share their candidate
  // cube: one union of their masks per base. A node two bases share is
  // listed twice; the callers' claims keep one.
  glm::ivec3 gbase[16];
  int group[16];
  uint64_t uni[16 * 8];  // words_ <= 8 here; larger cubes go point by point
  if (words_ > 8) {
    for (int i = 0; i < count; ++i)
      if (m[i] && need[size_t(i) * need_stride])
        for (int w = 0; w < words_; ++w)
          for (uint64_t b = bits[size_t(i) * words_ + w]; b; b &= b - 1)
            fn(node_of(base[i], w * 64 + std::countr_zero(b)));
    return;
  }
  const int ng = base_groups(base, m, count, gbase, group);
  std::fill(uni, uni + size_t(ng) * words_, 0);
  for (int i = 0; i < count; ++i)
    if (m[i] && need[size_t(i) * need_stride])
      for (int w = 0; w < words_; ++w)
        uni[size_t(group[i]) * words_ + w] |= bits[size_t(i) * words_ + w];
  for (int g = 0; g < ng; ++g)
    for (int w = 0; w < words_; ++w)
      for (uint64_t b = uni[size_t(g) * words_ + w]; b; b &= b - 1)
        fn(gbase[g] + offsets_[size_t(w * 64 + std::countr_zero(b))]);
}

void LightMeshMethod::visibility_block(const SurfacePoint* sp, int count, const uint8_t* need,
                                       float* S, RayCounters& rc) const {
  block_sets(sp, count, need, S, rc, one_value_);
}

void LightMeshMethod::block_sets(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                                 RayCounters& rc, bool one_value) const {
  const size_t nl = scene_.lights.size();
  glm::ivec3 base[16];
  int m[16];
  const uint64_t* bits[16];
  thread_local std::vector<uint64_t> local;
  local.resize(size_t(16) * words_);
  int own = 0;  // points whose set is not stored (not from the fill stage)
  int pending_index[16];
  for (int i = 0; i < count; ++i) {
    if (sp[i].pixel >= 0 && size_t(sp[i].pixel) < mask_valid_.size() &&
        mask_valid_[size_t(sp[i].pixel)]) {
      base[i] = base_of(sp[i].p);
      bits[i] = &masks_[size_t(sp[i].pixel) * words_];
      m[i] = 0;
      for (int w = 0; w < words_; ++w) m[i] += std::popcount(bits[i][w]);
    } else {
      pending_index[own++] = i;
    }
  }
  uint32_t settled = 0;  // points S was written for by the one-value rule
  if (own) {
    glm::ivec3 b2[16];
    int m2[16];
    SurfacePoint pending[16];
    for (int k = 0; k < own; ++k) pending[k] = sp[pending_index[k]];
    const uint64_t before = rc.segment;
    if (one_value) {
      thread_local std::vector<uint8_t> pneed;
      thread_local std::vector<float> pS;
      pneed.resize(16 * nl), pS.resize(16 * nl);
      for (int k = 0; k < own; ++k)
        std::copy(&need[size_t(pending_index[k]) * nl], &need[size_t(pending_index[k] + 1) * nl],
                  &pneed[size_t(k) * nl]);
      SetCounts sc;
      const uint32_t done =
          one_value_sets(pending, own, pneed.data(), pS.data(), b2, local.data(), m2, sc);
      rc.segment += sc.traced;
      skipped_.fetch_add(sc.skipped, std::memory_order_relaxed);
      for (int k = 0; k < own; ++k)
        if (done >> k & 1) {
          const int i = pending_index[k];
          settled |= 1u << i;
          for (size_t l = 0; l < nl; ++l)
            if (need[size_t(i) * nl + l]) S[size_t(i) * nl + l] = pS[size_t(k) * nl + l];
        }
    } else {
      interpolation_sets(pending, own, b2, local.data(), m2, rc);
    }
    segment_tests_.fetch_add(rc.segment - before, std::memory_order_relaxed);
    for (int k = 0; k < own; ++k) {
      const int i = pending_index[k];
      base[i] = b2[k], m[i] = m2[k], bits[i] = &local[size_t(k) * words_];
    }
  }
  // Empty sets: the shadow ray of rt (formula (1)).
  for (int i = 0; i < count; ++i)
    if (m[i] == 0 && !(settled >> i & 1))
      for (size_t l = 0; l < nl; ++l)
        if (need[size_t(i) * nl + l]) S[size_t(i) * nl + l] = tracer_.shadow_ray(sp[i], int(l), rc);

  average_block(base, bits, m, count, need, S);
}

void LightMeshMethod::average_block(const glm::ivec3* base, const uint64_t* const* bits,
                                    const int* m, int count, const uint8_t* need, float* S) const {
  // Points with the same base share their candidate cube (in a 4x4 pixel
  // block most do).
  int group[16];
  glm::ivec3 gbase[16];
  const int ng = base_groups(base, m, count, gbase, group);
  if (!ng) return;
  CubeCache& cache = CubeCache::local(id_, words_);
  for (size_t l = 0; l < scene_.lights.size(); ++l)
    average_light(int(l), group, gbase, ng, bits, m, count, need, S, cache);
}

void LightMeshMethod::average_light(int l, const int* group, const glm::ivec3* gbase, int ng,
                                    const uint64_t* const* bits, const int* m, int count,
                                    const uint8_t* need, float* S, CubeCache& cache) const {
  const size_t nl = scene_.lights.size();
  const size_t W = size_t(words_);
  // [group][word]: the union of the group's sets; the cube's 1 and other
  // nodes as far as the sets need them (cube_values). On the stack for cubes of up to 512
  // nodes (r/h < 3.5); raw pointers, so that stores through S cannot make
  // the compiler reload them in the loops.
  constexpr size_t kStackWords = 16 * 8;
  uint64_t stack_masks[3 * kStackWords];
  thread_local std::vector<uint64_t> heap_masks;
  const size_t gw = size_t(ng) * W;
  uint64_t* uni = stack_masks;
  if (gw > kStackWords) {
    heap_masks.resize(3 * gw);
    uni = heap_masks.data();
  }
  uint64_t* ones = uni + gw;
  uint64_t* other = ones + gw;
  const glm::ivec3* offsets = offsets_.data();
  std::fill(uni, uni + gw, 0);
  bool any = false;
  for (int i = 0; i < count; ++i)
    if (m[i] && need[size_t(i) * nl + l]) {
      uint64_t* u = uni + size_t(group[i]) * W;
      for (size_t w = 0; w < W; ++w) u[w] |= bits[i][w];
      any = true;
    }
  if (!any) return;
  const NodeStore& store = *stores_[l];
  cube_values(l, gbase, ng, uni, cache, nullptr, ones, other);
  for (int i = 0; i < count; ++i) {
    if (!m[i] || !need[size_t(i) * nl + l]) continue;
    const size_t g = size_t(group[i]);
    S[size_t(i) * nl + l] =
        set_sum(bits[i], ones + g * W, other + g * W, W, store, gbase[g], offsets) / float(m[i]);
  }
}

void LightMeshMethod::cube_values(int l, const glm::ivec3* gbase, int ng, const uint64_t* want,
                                  CubeCache& cache, uint64_t* known, uint64_t* ones,
                                  uint64_t* other) const {
  const size_t W = size_t(words_), cube = offsets_.size();
  const NodeStore& store = *stores_[size_t(l)];
  thread_local std::vector<glm::ivec3> missing;
  thread_local std::vector<uint32_t> missing_at;  // group * K^3 + bit
  missing.clear(), missing_at.clear();
  for (int g = 0; g < ng; ++g) {
    const CubeCache::Entry e = cache.get(l, gbase[g]);
    const uint64_t* u = want + size_t(g) * W;
    for (size_t w = 0; w < W; ++w)
      for (uint64_t b = u[w] & ~e.known[w]; b; b &= b - 1) {
        const size_t bit = w * 64 + size_t(std::countr_zero(b));
        const glm::ivec3 node = gbase[g] + offsets_[bit];
        const uint16_t st = store.state(node);
        if (NodeStore::known(st)) {
          note_node(e, bit, store, st);
        } else {
          missing.push_back(node);
          missing_at.push_back(uint32_t(size_t(g) * cube + bit));
        }
      }
    // A copy: another group's base may share this entry's slot.
    for (size_t w = 0; w < W; ++w) {
      if (known) known[size_t(g) * W + w] = e.known[w];
      ones[size_t(g) * W + w] = e.ones[w], other[size_t(g) * W + w] = e.other[w];
    }
  }
  if (missing.empty()) return;
  // Computed here, lazily, in one batch (two bases may share a node).
  std::vector<glm::ivec3> batch(missing);
  std::sort(batch.begin(), batch.end(),
            [](glm::ivec3 a, glm::ivec3 b) { return brick_order(a) < brick_order(b); });
  batch.erase(std::unique(batch.begin(), batch.end()), batch.end());
  lazy_nodes_.fetch_add(batch.size(), std::memory_order_relaxed);
  for (const glm::ivec3& n : batch) stores_[size_t(l)]->claim(n);
  compute_nodes(l, batch);
  for (size_t k = 0; k < missing.size(); ++k) {
    const size_t g = missing_at[k] / cube, bit = missing_at[k] % cube;
    const CubeCache::Entry e = cache.get(l, gbase[g]);
    note_node(e, bit, store, store.state(missing[k]));
    const uint64_t b = uint64_t(1) << (bit & 63);
    if (known) known[g * W + (bit >> 6)] |= e.known[bit >> 6] & b;
    ones[g * W + (bit >> 6)] |= e.ones[bit >> 6] & b;
    other[g * W + (bit >> 6)] |= e.other[bit >> 6] & b;
  }
}

void LightMeshMethod::visibility(const Tracer&, const SurfacePoint& sp, int depth,
                                 const uint8_t* need, float* S, RayCounters& rc) const {
  visibility_at_depth(&sp, 1, depth, need, S, rc);
}

void LightMeshMethod::visibility_at_depth(const SurfacePoint* sp, int count, int depth,
                                          const uint8_t* need, float* S, RayCounters& rc) const {
  if (depth > 0 && !secondary_) {
    const size_t nl = scene_.lights.size();
    for (int i = 0; i < count; ++i)
      for (size_t l = 0; l < nl; ++l)
        if (need[size_t(i) * nl + l]) S[size_t(i) * nl + l] = tracer_.shadow_ray(sp[i], int(l), rc);
    return;
  }
  block_sets(sp, count, need, S, rc, depth == 0 && one_value_);
}

void LightMeshMethod::fill(const HitBuffer& hits, const std::atomic<bool>* cancel,
                           std::atomic<int>* tiles_done, FillShare* share) {
  const int W = hits.width, H = hits.height;
  const size_t nl = scene_.lights.size();
  masks_.resize(hits.slots() * words_);  // uninitialised: see mask_valid_
  mask_valid_.assign(hits.slots(), 0);   // indexed as the hit buffer
  tbb::enumerable_thread_specific<std::vector<std::vector<glm::ivec3>>> requests(
      [nl] { return std::vector<std::vector<glm::ivec3>>(nl); });
  tbb::enumerable_thread_specific<SetCounts> counts;
  // The one-value rule needs node values while the sets are built: computed
  // lazily, a few at a time, which suits a thread-safe CPU module but not a
  // serial (GPU) one, and not a render whose nodes are shared out among
  // processes batch by batch.
  fill_one_value_ = one_value_ && module_.thread_safe() && !share;

  auto fill_tile = [&](const Tile& t) {
    auto& req = requests.local();
    SetCounts& sc = counts.local();
    std::vector<uint8_t> needs(16 * nl);
    SurfacePoint sp[16];
    size_t px[16];
    glm::ivec3 base[16];
    int m[16];
    thread_local std::vector<uint64_t> bits;
    bits.resize(size_t(16) * words_);
    // 4x4 pixel blocks: their sets are built together (shared packets).
    for_each_block(t, [&](const Tile& b) {
      const int n = block_points(hits, b, sp, needs.data(), px);
      if (!n) return;
      if (fill_one_value_) {
        one_value_sets(sp, n, needs.data(), nullptr, base, bits.data(), m, sc);
      } else {
        build_sets(sp, n, base, bits.data(), m, sc);
        note_sets(m, n);
      }
      for (int i = 0; i < n; ++i) {
        std::copy(&bits[size_t(i) * words_], &bits[size_t(i + 1) * words_],
                  &masks_[px[i] * words_]);
        mask_valid_[px[i]] = 1;
      }
      // Claim each node once per block and light: neighbouring sets share
      // most of their nodes. When every point with a set needs the same
      // lights (the usual case), one union serves them all.
      bool same = true;
      for (int i = 1; i < n && same; ++i)
        same = std::equal(&needs[0], &needs[nl], &needs[size_t(i) * nl]);
      if (same) {
        for_each_block_node(base, bits.data(), m, needs.data(), nl, n, [&](glm::ivec3 node) {
          for (size_t l = 0; l < nl; ++l)
            if (needs[l] && stores_[l]->claim(node)) req[l].push_back(node);
        });
      } else {
        for (size_t l = 0; l < nl; ++l)
          for_each_block_node(base, bits.data(), m, needs.data() + l, nl, n, [&](glm::ivec3 node) {
            if (stores_[l]->claim(node)) req[l].push_back(node);
          });
      }
    });
  };
  if (share)
    share->tiles(fill_tile);
  else
    for_each_tile(W, H, false, cancel, tiles_done, fill_tile);
  for (const SetCounts& sc : counts) {
    segment_tests_ += sc.traced;
    fill_streamed_ += sc.streamed;
    fill_skipped_ += sc.skipped, skipped_ += sc.skipped;
    fill_traced_ += sc.traced;
  }

  for (size_t l = 0; l < nl; ++l) {
    std::vector<glm::ivec3> nodes;
    for (auto& r : requests) nodes.insert(nodes.end(), r[l].begin(), r[l].end());
    if (share) nodes = share_claims(*share, nodes);
    std::sort(nodes.begin(), nodes.end(),
              [](glm::ivec3 a, glm::ivec3 b) { return brick_order(a) < brick_order(b); });
    if (share) nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    // A serial module (e.g. a GPU one) gets every node in one call: it can
    // batch layers and passes itself; thread-safe ones get parallel chunks.
    const size_t batch = module_.thread_safe() ? kBatch : std::max<size_t>(nodes.size(), 1);
    const size_t batches = (nodes.size() + batch - 1) / batch;
    const int64_t first_batch = share ? share->next_batch : 0;
    auto run = [&](size_t i) {
      if (share && (first_batch + int64_t(i)) % share->peers->size() != share->peers->rank())
        return;  // another process's batch
      std::vector<glm::ivec3> chunk(nodes.begin() + i * batch,
                                    nodes.begin() + std::min(nodes.size(), (i + 1) * batch));
      compute_nodes(int(l), chunk);
    };
    if (module_.thread_safe())
      tbb::parallel_for(size_t(0), batches, run);
    else
      for (size_t i = 0; i < batches; ++i) run(i);
    if (share) share_values(*share, int(l), nodes, batch, first_batch);
  }
}

int LightMeshMethod::block_points(const HitBuffer& hits, const Tile& b, SurfacePoint* sp,
                                  uint8_t* needs, size_t* px) const {
  const size_t nl = scene_.lights.size();
  int n = 0;
  for (int y = b.y0; y < b.y1; ++y)
    for (int x = b.x0; x < b.x1; ++x) {
      const size_t slot = hits.index(x, y);
      if (!hits.surfaces[slot].hit()) continue;
      Tracer::set_surface_point(hits.surfaces[slot], -1, sp[n]);
      if (tracer_.lights_needed(sp[n], &needs[size_t(n) * nl]) == 0) continue;
      px[n++] = slot;
    }
  return n;
}

LightMeshMethod::Replay LightMeshMethod::replay_fill(const HitBuffer& hits, int threads) const {
  tbb::enumerable_thread_specific<double> seconds(0.0);
  std::atomic<uint64_t> rays{0};
  const size_t nl = scene_.lights.size();
  for_each_tile(hits.width, hits.height, false, nullptr, nullptr, [&](const Tile& t) {
    RayLog log;
    {
      RayLog::Scope record(&log);
      std::vector<uint8_t> needs(16 * nl);
      SurfacePoint sp[16];
      size_t px[16];
      glm::ivec3 base[16];
      int m[16];
      std::vector<uint64_t> bits(size_t(16) * words_);
      SetCounts sc;
      for_each_block(t, [&](const Tile& b) {
        const int n = block_points(hits, b, sp, needs.data(), px);
        if (!n) return;
        // The fill's own rays: with the one-value rule (its node values are
        // all known by now: no module call), the probes and the full sets.
        if (fill_one_value_)
          one_value_sets(sp, n, needs.data(), nullptr, base, bits.data(), m, sc);
        else
          build_sets(sp, n, base, bits.data(), m, sc);
      });
    }
    const auto t0 = std::chrono::steady_clock::now();
    rays += tracer_.kernel().replay(log);
    seconds.local() += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  Replay r;
  for (double s : seconds) r.embree_s += s;
  r.embree_s /= std::max(1, threads);
  r.rays = rays.load();
  return r;
}

std::vector<std::vector<glm::ivec3>> LightMeshMethod::frame_nodes(const HitBuffer& hits) const {
  const size_t nl = scene_.lights.size();
  std::vector<std::vector<glm::ivec3>> out(nl);
  std::vector<uint64_t> bits(static_cast<size_t>(words_));
  std::vector<uint8_t> need(nl);
  RayCounters rc;
  for (int y = 0; y < hits.height; ++y)
    for (int x = 0; x < hits.width; ++x) {
      if (!hits.surface(x, y).hit()) continue;
      const SurfacePoint sp = hits.surface_point(x, y);
      if (tracer_.lights_needed(sp, need.data()) == 0) continue;
      glm::ivec3 base;
      if (interpolation_set(sp, &base, bits.data(), rc) == 0) continue;
      for (int w = 0; w < words_; ++w)
        for (uint64_t b = bits[size_t(w)]; b; b &= b - 1) {
          const glm::ivec3 n = node_of(base, w * 64 + std::countr_zero(b));
          for (size_t l = 0; l < nl; ++l)
            if (need[l]) out[l].push_back(n);
        }
    }
  auto zyx = [](glm::ivec3 a, glm::ivec3 b) {
    return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x);
  };
  for (auto& v : out) {
    std::sort(v.begin(), v.end(), zyx);
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return out;
}

nlohmann::json LightMeshMethod::stats() const {
  nlohmann::json touched = nlohmann::json::array();
  uint64_t bytes = 0, total_touched = 0, quantized = 0;
  for (const auto& s : stores_) {
    quantized += s->quantized();
    touched.push_back(s->touched());
    bytes += s->bytes();
    total_touched += s->touched();
  }
  return {{"module", module_.info().name},
          {"h", grid_.h},
          {"r", r_},
          {"origin", {grid_.origin.x, grid_.origin.y, grid_.origin.z}},
          {"dims", {grid_.dims.x, grid_.dims.y, grid_.dims.z}},
          {"nodes_touched", touched},
          {"node_rays", node_queries_.load()},
          {"lazy_nodes", lazy_nodes_.load()},
          {"segment_tests", segment_tests_.load()},
          {"fill_segment_tests",
           {{"asked", fill_traced_.load() + fill_skipped_.load()},
            {"traced", fill_traced_.load()},
            {"traced_in_streams", fill_streamed_.load()},
            {"answered_by_one_value", fill_skipped_.load()}}},
          {"segment_tests_answered_by_one_value", skipped_.load()},
          {"sets", sets_.load()},
          {"one_value_sets", one_value_sets_.load()},
          {"empty_sets", empty_sets_.load()},
          {"bytes", bytes},
          {"quantized_nodes", quantized},
          {"bytes_per_touched_node", total_touched ? double(bytes) / double(total_touched) : 0.0},
          {"mask_bytes", uint64_t(masks_.size() * sizeof(uint64_t) + mask_valid_.size())}};
}

}  // namespace lmm
