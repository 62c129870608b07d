// Breadth-first ray trees of a pixel block (see shade_block.h).
#include "pipeline/shade_block.h"

#include <algorithm>
#include <vector>

#include "pipeline/local_terms.h"
#include "pipeline/ray_weight.h"

namespace lmm {

namespace {

struct Node {
  SurfacePoint sp;
  glm::vec3 dir;
  int depth;
  float weight;  // pipeline/ray_weight.h
  bool hit;
  int child[2];  // reflection, refraction; -1: none
};

// batch(sp, count, depth, need, S, rc): S of up to 16 hits of one level.
template <class Batch>
void shade_trees(const Tracer& tracer, Batch&& batch_visibility, int n, const SurfacePoint* sp,
                 const glm::vec3* dir, const uint8_t* need, const float* S, glm::vec3* color,
                 RayCounters& rc) {
  const Scene& scene = tracer.scene();
  const size_t nl = scene.lights.size();
  thread_local std::vector<Node> nodes;
  thread_local std::vector<uint8_t> nneed;
  thread_local std::vector<float> nS;
  thread_local std::vector<Tracer::Secondary> sec;
  thread_local std::vector<glm::vec3> col;
  // Blocks without a mirror or glass hit (the usual case): local terms only.
  bool any_secondary = false;
  for (int k = 0; k < n && !any_secondary; ++k)
    any_secondary = tracer.shading()[sp[k].object].spawns;
  if (!any_secondary) {
    // local_terms16 has the cosine factor outside S_l (lmm's and rt's terms).
    if (!tracer.policy().includes_cosine()) {
      local_terms16(tracer, sp, n, need, S, color);
    } else {
      for (int k = 0; k < n; ++k)
        color[k] = tracer.local_term(sp[k], &need[size_t(k) * nl], &S[size_t(k) * nl]);
    }
    return;
  }
  nodes.clear();
  nneed.assign(need, need + size_t(n) * nl);
  nS.assign(S, S + size_t(n) * nl);
  for (int k = 0; k < n; ++k) nodes.push_back({sp[k], dir[k], 0, 1.0f, true, {-1, -1}});

  SurfacePoint batch[16];
  int batch_node[16];
  std::vector<uint8_t> bneed(16 * nl);
  std::vector<float> bS(16 * nl);
  size_t begin = 0, end = nodes.size();
  while (begin < end) {
    sec.resize(end - begin);
    for (size_t i = begin; i < end; ++i)
      if (nodes[i].hit && nodes[i].depth < scene.max_depth)
        sec[i - begin] = tracer.secondary_rays(nodes[i].sp, nodes[i].dir);
      else
        sec[i - begin] = Tracer::Secondary{};
    for (int kind = 0; kind < 2; ++kind)
      for (size_t i = begin; i < end; ++i) {
        const Tracer::Secondary& s = sec[i - begin];
        if (!(kind == 0 ? s.reflect : s.refract)) continue;
        const Material& m = scene.material_of(nodes[i].sp.object);
        const float w =
            kind == 0 ? reflect_weight(nodes[i].weight, m) : refract_weight(nodes[i].weight, m);
        if (w < kMinRayWeight) continue;
        const glm::vec3 o = kind == 0 ? s.reflect_org : s.refract_org;
        const glm::vec3 d = kind == 0 ? s.reflect_dir : s.refract_dir;
        ++(kind == 0 ? rc.reflection : rc.refraction);
        const RayHitRecord h = tracer.closest_hit(o, d);
        Node c{};
        c.dir = d, c.depth = nodes[i].depth + 1, c.weight = w, c.hit = h.hit(),
        c.child[0] = c.child[1] = -1;
        nneed.resize(nneed.size() + nl, 0);
        nS.resize(nS.size() + nl, 0.0f);
        if (c.hit) {
          c.sp = tracer.surface_point(h, d);
          tracer.lights_needed(c.sp, &nneed[nodes.size() * nl]);
        }
        nodes[i].child[kind] = int(nodes.size());
        nodes.push_back(c);
      }
    // S_l of the new level's hits that need it, 16 at a time.
    const size_t next = nodes.size();
    int count = 0;
    auto flush = [&] {
      if (!count) return;
      batch_visibility(batch, count, nodes[size_t(batch_node[0])].depth, bneed.data(), bS.data(),
                       rc);
      for (int j = 0; j < count; ++j)
        std::copy(&bS[size_t(j) * nl], &bS[size_t(j + 1) * nl], &nS[size_t(batch_node[j]) * nl]);
      count = 0;
    };
    for (size_t i = end; i < next; ++i) {
      if (!nodes[i].hit) continue;
      const uint8_t* ni = &nneed[i * nl];
      if (std::none_of(ni, ni + nl, [](uint8_t v) { return v != 0; })) continue;
      batch[count] = nodes[i].sp, batch_node[count] = int(i);
      std::copy(ni, ni + nl, &bneed[size_t(count) * nl]);
      if (++count == 16) flush();
    }
    flush();
    begin = end, end = next;
  }

  // Bottom up (children come after their parents): shade_point's sums.
  col.resize(nodes.size());
  for (size_t i = nodes.size(); i-- > 0;) {
    const Node& nd = nodes[i];
    if (!nd.hit) {
      col[i] = scene.background;
      continue;
    }
    glm::vec3 c = tracer.local_term(nd.sp, &nneed[i * nl], &nS[i * nl]);
    if (nd.depth < scene.max_depth) {
      const Material& m = scene.material_of(nd.sp.object);
      if (nd.child[0] >= 0) c += m.ks * col[size_t(nd.child[0])];
      if (nd.child[1] >= 0) c += m.kt * col[size_t(nd.child[1])];
    }
    col[i] = c;
  }
  std::copy(col.begin(), col.begin() + n, color);
}

}  // namespace

void shade_block_lmm(const Tracer& tracer, const LightMeshMethod& lmm, int n,
                     const SurfacePoint* sp, const glm::vec3* dir, const uint8_t* need,
                     const float* S, glm::vec3* color, RayCounters& rc) {
  shade_trees(
      tracer,
      [&](const SurfacePoint* b, int count, int depth, const uint8_t* bn, float* bs,
          RayCounters& r) { lmm.visibility_at_depth(b, count, depth, bn, bs, r); },
      n, sp, dir, need, S, color, rc);
}

void shade_block_batched(const Tracer& tracer, int n, const SurfacePoint* sp, const glm::vec3* dir,
                         const uint8_t* need, const float* S, glm::vec3* color, RayCounters& rc) {
  const LightVisibility& policy = tracer.policy();
  shade_trees(
      tracer,
      [&](const SurfacePoint* b, int count, int depth, const uint8_t* bn, float* bs,
          RayCounters& r) { policy.visibility_batch(tracer, b, count, depth, bn, bs, r); },
      n, sp, dir, need, S, color, rc);
}

}  // namespace lmm
