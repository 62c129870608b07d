// Penumbrae sized by the light and the blockers (see penumbra.h).
#include "pipeline/penumbra.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/ray_offset.h"
#include "pipeline/area_light.h"

namespace lmm {

namespace {

// The blocker search covers s = kSearch * R around P: blockers up to the
// middle of the way to the light (P's cone towards the disk has radius R/2
// there). On the level with 2 <= s / step < 4.
constexpr float kSearch = 0.5f, kSearchRatio = 2.0f;
// Interpolation on the level with 2 <= r / step < 4.
constexpr float kRatio = 2.0f;
// Below this radius (in base steps) the grid cannot show the penumbra.
constexpr float kHardBelow = 0.75f;
// Sample points of the light's disk for its mean cosine.
constexpr int kCosineSamples = 32;
// The largest penumbra half-width modelled, in light radii (a blocker at
// two thirds of the way to the light); wider ones are cut to it.
constexpr float kWidestPenumbra = 2.0f;
constexpr int kMaxLevels = 12;

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) {
  return glm::dot(ng, dir) >= 0.0f ? ng : -ng;
}

}  // namespace

PenumbraMesh::PenumbraMesh(const Scene& scene, const EmbreeKernel& kernel, VisibilityModule& module,
                           const LightMeshGrid& base)
    : scene_(scene),
      kernel_(kernel),
      module_(module),
      tolerance_(float(base.h * 1e-4)),
      host_transparency_(!module.handles_transparency() && scene.has_transparency()),
      host_distances_(!module.has_blocker_distance()) {
  float widest = 0;
  for (const PointLight& l : scene.lights) {
    radius_.push_back(l.radius);
    widest = std::max(widest, l.radius);
  }
  // Levels up to the one whose standard radius covers the widest penumbra.
  const double r_cap = kKernel * kWidestPenumbra * widest;
  for (int L = 0; L < kMaxLevels; ++L) {
    Level lv;
    lv.scale = 1 << L;
    lv.grid.origin = base.origin;
    lv.grid.h = base.h * lv.scale;
    for (int a = 0; a < 3; ++a) lv.grid.dims[a] = (base.dims[a] - 1) / lv.scale + 1;
    for (int a = 0; a < 3; ++a) lv.bdims[a] = (lv.grid.dims[a] + kBrickEdge - 1) / kBrickEdge;
    const size_t nb = size_t(lv.bdims.x) * size_t(lv.bdims.y) * size_t(lv.bdims.z);
    for (size_t l = 0; l < scene.lights.size(); ++l) {
      lv.bricks.emplace_back(new std::atomic<Brick*>[nb]);
      for (size_t i = 0; i < nb; ++i) lv.bricks.back()[i].store(nullptr);
    }
    const bool last = kRatio * lv.grid.h >= r_cap ||
                      (lv.grid.dims.x <= 2 && lv.grid.dims.y <= 2 && lv.grid.dims.z <= 2);
    levels_.push_back(std::move(lv));
    if (last) break;
  }
}

PenumbraMesh::~PenumbraMesh() {
  for (Level& lv : levels_) {
    const size_t nb = size_t(lv.bdims.x) * size_t(lv.bdims.y) * size_t(lv.bdims.z);
    for (auto& b : lv.bricks)
      for (size_t i = 0; i < nb; ++i) delete b[i].load();
  }
}

glm::vec3 PenumbraMesh::position(const Level& lv, glm::ivec3 n) const {
  // The base grid's node scale * n, in double as the base grid places it.
  return glm::vec3(levels_[0].grid.position(n * lv.scale));
}

const PenumbraMesh::Brick& PenumbraMesh::brick(int L, int l, glm::ivec3 n) const {
  const Level& lv = levels_[size_t(L)];
  const glm::ivec3 b = n / kBrickEdge;
  std::atomic<Brick*>& slot = lv.bricks[size_t(
      l)][(size_t(b.z) * size_t(lv.bdims.y) + size_t(b.y)) * size_t(lv.bdims.x) + size_t(b.x)];
  if (Brick* p = slot.load(std::memory_order_acquire)) return *p;
  // The whole brick, its in-range nodes in a fixed order: a node's value
  // depends on its brick alone.
  auto fresh = std::make_unique<Brick>();
  glm::vec3 pts[kBrickNodes];
  int idx[kBrickNodes], count = 0;
  for (int i = 0; i < kBrickNodes; ++i) {
    fresh->v[i] = 0.0f, fresh->t[i] = INFINITY;
    const glm::ivec3 m = b * kBrickEdge + glm::ivec3(i & 3, (i >> 2) & 3, i >> 4);
    if (m.x >= lv.grid.dims.x || m.y >= lv.grid.dims.y || m.z >= lv.grid.dims.z) continue;
    pts[count] = position(lv, m), idx[count++] = i;
  }
  float v[kBrickNodes], t[kBrickNodes];
  if (host_distances_) {
    module_.query(uint32_t(l), pts, size_t(count), v);
    const glm::vec3 c = scene_.lights[size_t(l)].position;
    uint64_t rays = 0;
    for (int k = 0; k < count; ++k) {
      t[k] = INFINITY;
      if (v[k] > 0.0f) continue;
      t[k] = kernel_.opaque_blocker(pts[k], c, tolerance_);
      ++rays;
    }
    host_blocker_rays_ += rays;
  } else {
    module_.query_blockers(uint32_t(l), pts, size_t(count), v, t);
  }
  const glm::vec3 c = scene_.lights[size_t(l)].position;
  for (int k = 0; k < count; ++k) {
    float x = std::clamp(v[k], 0.0f, 1.0f);
    if (host_transparency_ && x > 0.0f) x *= kernel_.transparent_transmittance(pts[k], c);
    fresh->v[idx[k]] = x;
    fresh->t[idx[k]] = t[k] > 0.0f ? t[k] : INFINITY;
  }
  node_queries_ += uint64_t(count);
  Brick* expected = nullptr;
  if (slot.compare_exchange_strong(expected, fresh.get(), std::memory_order_acq_rel)) {
    ++bricks_;
    return *fresh.release();
  }
  return *expected;  // another thread's, the same values
}

int PenumbraMesh::level_for(float r, float ratio) const {
  int L = 0;
  while (L + 1 < levels() && r >= ratio * float(levels_[size_t(L + 1)].grid.h)) ++L;
  return L;
}

float PenumbraMesh::mean_cosine(const SurfacePoint& sp, int light) const {
  // The disk of radius R through c facing P, as method area samples it.
  const glm::vec3 c = scene_.lights[size_t(light)].position;
  const float R = radius_[size_t(light)];
  const glm::vec3 toc = c - sp.p;
  const float d = glm::length(toc);
  const glm::vec3 w = d > 0.0f ? toc / d : sp.n;
  const glm::vec3 a = std::fabs(w.x) > 0.5f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  const glm::vec3 e1 = glm::normalize(glm::cross(a, w)), e2 = glm::cross(w, e1);
  const glm::vec2 shift = area_sample_shift(sp.p, light);
  float sum = 0.0f;
  for (int i = 0; i < kCosineSamples; ++i) {
    const glm::vec2 q2 = area_disk_sample(i, kCosineSamples, shift.x, shift.y);
    const glm::vec3 L = toc + R * (q2.x * e1 + q2.y * e2);
    const float len = glm::length(L);
    const float cosine = len > 0.0f ? glm::dot(sp.n, L) / len : 0.0f;
    if (cosine > 0.0f) sum += cosine;
  }
  return sum / float(kCosineSamples);
}

float PenumbraMesh::point_term(const SurfacePoint& sp, int light, RayCounters& rc) const {
  // rt's operations exactly (as AreaLights' radius 0): cosine times S.
  const glm::vec3 c = scene_.lights[size_t(light)].position;
  const glm::vec3 org = offset_origin(sp.p, side(sp.ng, c - sp.p), sp.scale);
  ++rc.shadow;
  return glm::dot(sp.n, glm::normalize(c - sp.p)) * kernel_.transmittance(org, c);
}

PenumbraMesh::Estimate PenumbraMesh::estimate(const SurfacePoint& sp, int l,
                                              RayCounters& rc) const {
  Estimate e;
  const float R = radius_[size_t(l)];
  if (!(R > 0.0f)) {
    e.visibility = point_term(sp, l, rc);
    e.cosine = 1.0f;
    return e;
  }
  e.cosine = mean_cosine(sp, l);
  if (!(e.cosine > 0.0f)) {
    e.path = Path::Lit;  // the light is wholly behind the surface: no term
    return e;
  }
  const glm::vec3 c = scene_.lights[size_t(l)].position;
  const glm::vec3 toc = c - sp.p;
  const float d = glm::length(toc);
  const glm::vec3 u = toc / d;

  // P's own ray to the centre: its blocker, and the hard shadow's value.
  const glm::vec3 org = offset_origin(sp.p, side(sp.ng, toc), sp.scale);
  const float t_own = kernel_.opaque_blocker(org, c, 0.0f);
  ++rc.shadow;
  float T_own = 0.0f;
  if (t_own == INFINITY) {
    T_own = 1.0f;
    if (kernel_.has_transparency()) T_own = kernel_.transmittance(org, c), ++rc.shadow;
  }

  // The blocker search.
  const float s = std::min(kSearch * R, kKernel * kWidestPenumbra * R);
  const int C = level_for(s, kSearchRatio);
  const Level& cl = levels_[size_t(C)];
  const float hc = float(cl.grid.h), s2 = s * s;
  const glm::dvec3 rel = (glm::dvec3(sp.p) - cl.grid.origin) / cl.grid.h;
  const glm::ivec3 lo = glm::max(glm::ivec3(glm::ceil(rel - double(s / hc))), glm::ivec3(0));
  const glm::ivec3 hi =
      glm::min(glm::ivec3(glm::floor(rel + double(s / hc))), cl.grid.dims - glm::ivec3(1));
  int searched = 0, zeros = 0, ones = 0;
  double tau_sum = t_own < INFINITY ? double(t_own) : 0.0;
  e.blockers = t_own < INFINITY ? 1 : 0;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const glm::ivec3 n(x, y, z);
        const glm::vec3 xp = position(cl, n), dx = xp - sp.p;
        if (glm::dot(dx, dx) >= s2 || !(glm::dot(sp.n, dx) > 1e-4f * hc)) continue;
        const Brick& b = brick(C, l, n);
        const int i = local(n);
        ++searched;
        zeros += b.v[i] == 0.0f, ones += b.v[i] == 1.0f;
        const float tb = b.t[i];
        if (!(tb < INFINITY)) continue;
        // The node's blocker, seen from P: at axis distance a + tb, off the
        // axis by the node's offset shrunk towards the light.
        const float a = glm::dot(dx, u);
        const float lateral = glm::length(dx - a * u);
        const float dn = glm::length(c - xp);
        const float tau = a + tb;
        if (!(tau > 0.0f) || !(tau < d)) continue;
        if (lateral * std::max(0.0f, 1.0f - tb / dn) > R * tau / d) continue;
        tau_sum += tau, ++e.blockers;
      }
  search_reads_ += uint64_t(searched);

  if (e.blockers == 0 && ones == searched && T_own == 1.0f) {
    e.path = Path::Lit;
    e.visibility = 1.0f;
    return e;
  }
  float r = kRatio * float(levels_[0].grid.h);  // no blocker: transparent shadows only
  if (e.blockers > 0) {
    e.tau = float(tau_sum / e.blockers);
    const float w = R * e.tau / std::max(d - e.tau, 0.05f * d);
    r = std::min(kKernel * w, kKernel * kWidestPenumbra * R);
    if (t_own < INFINITY && searched >= 4 && zeros == searched) {
      e.path = Path::Umbra;
      return e;
    }
  }
  if (r < kHardBelow * float(levels_[0].grid.h)) {
    e.path = Path::Hard;
    e.visibility = T_own;
    return e;
  }

  // Rule (2) with radius r on level L: nodes within r in front of P's
  // tangent plane whose segment from P cuts no surface (hits within the
  // node tolerance of the node not counted), 16 rays to a packet.
  e.path = Path::Interpolated;
  e.radius = r;
  e.level = level_for(r, kRatio);
  const Level& lv = levels_[size_t(e.level)];
  const float h = float(lv.grid.h), r2 = r * r, margin = 1e-4f * h;
  const glm::dvec3 q = (glm::dvec3(sp.p) - lv.grid.origin) / lv.grid.h;
  const glm::ivec3 a0 = glm::max(glm::ivec3(glm::ceil(q - double(r / h))), glm::ivec3(0));
  const glm::ivec3 a1 =
      glm::min(glm::ivec3(glm::floor(q + double(r / h))), lv.grid.dims - glm::ivec3(1));
  const glm::vec3 o = offset_origin(sp.p, sp.ngf, sp.scale);
  alignas(64) RTCRay16 rays;
  alignas(64) int valid[16];
  float vals[16];
  int lanes = 0;
  double sum = 0.0;
  uint64_t tests = 0;
  auto flush = [&] {
    if (!lanes) return;
    for (int k = lanes; k < 16; ++k) {
      // Unused lanes copy lane 0, masked off: Debian's Embree asserts on garbage.
      rays.org_x[k] = rays.org_x[0], rays.org_y[k] = rays.org_y[0], rays.org_z[k] = rays.org_z[0];
      rays.dir_x[k] = rays.dir_x[0], rays.dir_y[k] = rays.dir_y[0], rays.dir_z[k] = rays.dir_z[0];
      rays.tnear[k] = 0.0f, rays.tfar[k] = rays.tfar[0];
      rays.time[k] = 0.0f, rays.mask[k] = 0xFFFFFFFFu, rays.flags[k] = 0;
      valid[k] = 0;
    }
    kernel_.occluded16(valid, rays, /*see_transparent=*/true, /*coherent=*/false);
    for (int k = 0; k < lanes; ++k)
      if (rays.tfar[k] >= 0.0f) sum += vals[k], ++e.nodes;
    tests += uint64_t(lanes);
    lanes = 0;
  };
  for (int z = a0.z; z <= a1.z; ++z)
    for (int y = a0.y; y <= a1.y; ++y)
      for (int x = a0.x; x <= a1.x; ++x) {
        const glm::ivec3 n(x, y, z);
        const glm::vec3 xp = position(lv, n), dx = xp - sp.p;
        if (glm::dot(dx, dx) >= r2 || !(glm::dot(sp.n, dx) > margin)) continue;
        const glm::vec3 seg = xp - o;
        const float len = glm::length(seg);
        if (!(len > margin)) continue;
        const Brick& b = brick(e.level, l, n);
        const int k = lanes;
        rays.org_x[k] = o.x, rays.org_y[k] = o.y, rays.org_z[k] = o.z;
        rays.dir_x[k] = seg.x / len, rays.dir_y[k] = seg.y / len, rays.dir_z[k] = seg.z / len;
        rays.tnear[k] = 0.0f, rays.tfar[k] = len - margin;
        rays.time[k] = 0.0f, rays.mask[k] = 0xFFFFFFFFu, rays.flags[k] = 0;
        valid[k] = -1;
        vals[k] = b.v[local(n)];
        if (++lanes == 16) flush();
      }
  flush();
  rc.segment += tests;
  segment_tests_ += tests;
  if (e.nodes == 0) {
    e.path = Path::Empty;
    e.visibility = T_own;
  } else {
    e.visibility = float(sum / e.nodes);
  }
  return e;
}

void PenumbraMesh::visibility(const Tracer&, const SurfacePoint& sp, int, const uint8_t* need,
                              float* S, RayCounters& rc) const {
  for (size_t l = 0; l < scene_.lights.size(); ++l) {
    if (!need[l]) continue;
    const Estimate e = estimate(sp, int(l), rc);
    switch (e.path) {
      case Path::Point:
        S[l] = e.visibility;
        break;
      case Path::Lit:
        ++lit_, S[l] = e.cosine * e.visibility;
        break;
      case Path::Umbra:
        ++umbra_, S[l] = 0.0f;
        break;
      case Path::Hard:
        ++hard_, S[l] = e.cosine * e.visibility;
        break;
      case Path::Interpolated:
        ++interpolated_, S[l] = e.cosine * e.visibility;
        break;
      case Path::Empty:
        ++empty_, S[l] = e.cosine * e.visibility;
        break;
    }
  }
}

nlohmann::json PenumbraMesh::stats() const {
  nlohmann::json steps = nlohmann::json::array();
  for (const Level& lv : levels_) steps.push_back(lv.grid.h);
  return {{"penumbra", "light"},
          {"level_steps", steps},
          {"points",
           {{"lit", lit_.load()},
            {"umbra", umbra_.load()},
            {"hard", hard_.load()},
            {"interpolated", interpolated_.load()},
            {"empty_set", empty_.load()}}},
          {"segment_tests", segment_tests_.load()},
          {"search_node_reads", search_reads_.load()},
          {"bricks", bricks_.load()},
          {"node_queries", node_queries_.load()},
          {"bytes", bricks_.load() * sizeof(Brick)},
          {"blocker_distances", host_distances_ ? "host rays" : "module"},
          {"host_blocker_rays", host_blocker_rays_.load()}};
}

}  // namespace lmm
