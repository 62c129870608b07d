// Penumbrae sized by the light and the blockers (see penumbra.h).
#include "pipeline/penumbra.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/dark_nodes.h"
#include "core/ray_offset.h"
#include "pipeline/area_light.h"
#include "pipeline/penumbra_lanes.h"

namespace lmm {

namespace {

// The blocker search covers s = kSearch * R around P, on the level with
// 2 <= s / step < 4 (kSearch measured against the area reference:
// docs/benchmarks.md, "The blocker search's radius").
constexpr float kSearch = 0.35f, kSearchRatio = 2.0f;
// Interpolation on the level with 1.6 <= r / step < 3.2 (measured against
// the area reference with 2, 1.9, ..., 1.4: docs/benchmarks.md, "The ball's
// level"; 1.6 holds 9-70 candidates in a half ball).
constexpr float kRatio = 1.6f;
// The radius (in base steps) where only transparent surfaces shadow P (no
// opaque blocker gives a distance): a narrow penumbra on the finest level.
constexpr float kTransparentRadius = 2.0f;
// Below this radius (in base steps) the grid cannot show the penumbra.
constexpr float kHardBelow = 0.75f;
// Sample points of the light's disk for its mean cosine.
constexpr int kCosineSamples = 32;
// The largest penumbra half-width modelled, in light radii (a blocker at
// 8/9 of the way to the light); wider ones are cut to it.
constexpr float kWidestPenumbra = 8.0f;
constexpr int kMaxLevels = 12;
// A pixel block (or a batch of secondary hits) shares one blocker search
// when its points lie within this share of the search radius of their
// centroid and their normals within PenumbraMesh::kShareCos of their mean.
constexpr float kShareSpread = 0.1f;

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) {
  return glm::dot(ng, dir) >= 0.0f ? ng : -ng;
}

// Where P's own ray to the light's centre c starts (rt's shadow ray's
// origin: off the surface on the light's side).
glm::vec3 own_origin(const SurfacePoint& sp, glm::vec3 c) {
  return offset_origin(sp.p, side(sp.ng, c - sp.p), sp.scale);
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
  // The mean cosine's points: the first kCosineSamples of the R2 sequence,
  // unshifted, so that it is a smooth function of the point (no noise).
  for (int i = 0; i < kCosineSamples; ++i) {
    const glm::vec2 q = area_disk_sample(i, kCosineSamples, 0.0f, 0.0f);
    disk_x_.push_back(q.x), disk_y_.push_back(q.y);
  }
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
    // The base grid's node scale * n, in double as the base grid places it.
    std::vector<float>* axis[3] = {&lv.x, &lv.y, &lv.z};
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < lv.grid.dims[a]; ++i)
        axis[a]->push_back(float(base.origin[a] + base.h * double(i * lv.scale)));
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

void PenumbraMesh::ball_box(int L, glm::vec3 p, float r, glm::ivec3& lo, glm::ivec3& hi) const {
  const Level& lv = levels_[size_t(L)];
  const glm::dvec3 q = (glm::dvec3(p) - lv.grid.origin) / lv.grid.h;
  // Capped at the lattice's size: a radius beyond it (a light of radius 1e9)
  // covers the whole lattice, and the bounds must stay ints.
  const double rh =
      std::min(double(r) / lv.grid.h, double(lv.grid.dims.x + lv.grid.dims.y + lv.grid.dims.z));
  // One node of slack each side: the bounds are in double, the ball's test in float.
  lo = glm::max(glm::ivec3(glm::ceil(q - rh)) - 1, glm::ivec3(0));
  hi = glm::min(glm::ivec3(glm::floor(q + rh)) + 1, lv.grid.dims - 1);
}

float PenumbraMesh::box_value(int L, int l, glm::ivec3 lo, glm::ivec3 hi) const {
  if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return NAN;
  float v0 = NAN;
  for (int z = lo.z >> 2; z <= hi.z >> 2; ++z)
    for (int y = lo.y >> 2; y <= hi.y >> 2; ++y)
      for (int x = lo.x >> 2; x <= hi.x >> 2; ++x) {
        const float s = brick(L, l, glm::ivec3(x, y, z) * kBrickEdge).same;
        if (!(s == s) || (v0 == v0 && s != v0)) return NAN;
        v0 = s;
      }
  return v0;
}

const PenumbraMesh::Brick& PenumbraMesh::compute_brick(int L, int l, glm::ivec3 b) const {
  const Level& lv = levels_[size_t(L)];
  std::atomic<Brick*>& slot = lv.bricks[size_t(l)][brick_slot(lv, b)];
  // The whole brick, its in-range nodes in a fixed order: a node's value
  // depends on its brick alone.
  auto fresh = std::make_unique<Brick>();
  glm::vec3 pts[kBrickNodes];
  glm::ivec3 base[kBrickNodes];  // on the module's grid (the finest level's)
  int idx[kBrickNodes], count = 0;
  for (int i = 0; i < kBrickNodes; ++i) {
    fresh->v[i] = 0.0f, fresh->t[i] = INFINITY;
    const glm::ivec3 m = b * kBrickEdge + glm::ivec3(i & 3, (i >> 2) & 3, i >> 4);
    if (m.x >= lv.grid.dims.x || m.y >= lv.grid.dims.y || m.z >= lv.grid.dims.z) continue;
    base[count] = m * lv.scale;
    pts[count] = position(lv, m), idx[count++] = i;
  }
  float v[kBrickNodes], t[kBrickNodes];
  if (host_distances_) {
    module_.query(uint32_t(l), pts, size_t(count), v, base);
    // The shadowed nodes' blockers, in packets (node_blockers).
    uint32_t rays = 0;
    dark_node_blockers(
        &pts[0].x, uint32_t(count), v, t,
        [&](const float* xs, uint32_t m, float* ds) {
          kernel_.node_blockers(xs, m, scene_.lights[size_t(l)].position, tolerance_, ds);
          return true;
        },
        &rays);
    host_blocker_rays_ += uint64_t(rays);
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
  fresh->same = count ? fresh->v[idx[0]] : NAN;
  for (int k = 0; k < count; ++k) {
    if (fresh->v[idx[k]] != fresh->same) fresh->same = NAN;
    if (fresh->v[idx[k]] == 1.0f) fresh->lit |= uint64_t(1) << idx[k];
    if (fresh->t[idx[k]] < INFINITY) fresh->blocked |= uint64_t(1) << idx[k];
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

void PenumbraMesh::mean_cosines(const SurfacePoint* sp, int n, int light, float* out) const {
  // The disk of radius R through c facing P, as method area samples it.
  const glm::vec3 c = scene_.lights[size_t(light)].position;
  const float R = radius_[size_t(light)], rr = R * R;
  // n.(toc + R (x e1 + y e2)) and |toc + R (x e1 + y e2)|^2 are linear and
  // quadratic in (x, y): their coefficients per point, then the samples
  // with the points as the lanes of a vector loop (each point's sum in the
  // samples' order).
  alignas(64) float nc[16], n1[16], n2[16], c1[16], c2[16], cc[16], sum[16];
  for (int k = 0; k < n; ++k) {
    const SurfacePoint& s = sp[k];
    const glm::vec3 toc = c - s.p;
    const float d = glm::length(toc);
    const glm::vec3 w = d > 0.0f ? toc / d : s.n;
    const glm::vec3 a = std::fabs(w.x) > 0.5f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 e1 = glm::normalize(glm::cross(a, w)), e2 = glm::cross(w, e1);
    nc[k] = glm::dot(s.n, toc), n1[k] = R * glm::dot(s.n, e1), n2[k] = R * glm::dot(s.n, e2);
    c1[k] = 2.0f * R * glm::dot(toc, e1), c2[k] = 2.0f * R * glm::dot(toc, e2);
    cc[k] = glm::dot(toc, toc);
  }
  for (int k = 0; k < 16; ++k) {
    sum[k] = 0.0f;
    if (k < n) continue;  // unused lanes: the first point's sums, dropped
    nc[k] = nc[0], n1[k] = n1[0], n2[k] = n2[0], c1[k] = c1[0], c2[k] = c2[0], cc[k] = cc[0];
  }
  for (int i = 0; i < kCosineSamples; ++i) {
    const float x = disk_x_[size_t(i)], y = disk_y_[size_t(i)], q = rr * (x * x + y * y);
    for (int k = 0; k < 16; ++k) {
      const float num = nc[k] + n1[k] * x + n2[k] * y;
      // |toc + R (x e1 + y e2)|^2 >= (d - R)^2 > 0 outside the light; inside
      // it the point may be on the disk: a 0 guard, no branch.
      const float len2 = std::max(cc[k] + c1[k] * x + c2[k] * y + q, 1e-30f);
      sum[k] += std::max(num, 0.0f) / std::sqrt(len2);
    }
  }
  for (int k = 0; k < n; ++k) out[k] = sum[k] / float(kCosineSamples);
}

float PenumbraMesh::mean_cosine(const SurfacePoint& sp, int light) const {
  float c;
  mean_cosines(&sp, 1, light, &c);
  return c;
}

float PenumbraMesh::point_term(const SurfacePoint& sp, int light, RayCounters& rc) const {
  // rt's operations exactly (as AreaLights' radius 0): cosine times S.
  const glm::vec3 c = scene_.lights[size_t(light)].position;
  const glm::vec3 org = own_origin(sp, c);
  ++rc.shadow;
  return glm::dot(sp.n, glm::normalize(c - sp.p)) * kernel_.transmittance(org, c);
}

PenumbraMesh::Search PenumbraMesh::search(glm::vec3 p, glm::vec3 normal, int l) const {
  const float R = radius_[size_t(l)];
  const glm::vec3 toc = scene_.lights[size_t(l)].position - p;
  const float d = glm::length(toc);
  const glm::vec3 u = toc / d;
  // The blocker search, brick by brick: a brick whose nodes all hold 1 has
  // no blocker and is passed over whole.
  const float s = std::min(kSearch * R, kKernel * kWidestPenumbra * R);
  const int C = level_for(s, kSearchRatio);
  const Level& cl = levels_[size_t(C)];
  const float hc = float(cl.grid.h), s2 = s * s;
  // Each blocker weighted by (1 - (|x - P| / s)^2)^2 so that a node
  // entering or leaving the search does not make the mean jump.
  Search f;
  glm::ivec3 lo, hi;
  ball_box(C, p, s, lo, hi);
  uint64_t reads = 0;
  for (int bz = lo.z >> 2; bz <= hi.z >> 2; ++bz)
    for (int by = lo.y >> 2; by <= hi.y >> 2; ++by)
      for (int bx = lo.x >> 2; bx <= hi.x >> 2; ++bx) {
        const glm::ivec3 b0 = glm::ivec3(bx, by, bz) * kBrickEdge;
        const glm::ivec3 n0 = glm::max(lo, b0) - b0, n1 = glm::min(hi, b0 + (kBrickEdge - 1)) - b0;
        // A brick whose box lies wholly outside the search ball or behind
        // p's plane, by a margin far above the node test's rounding, holds no
        // node the test keeps: passed over before its values are needed.
        const glm::vec3 blo = position(cl, b0 + n0) - p, bhi = position(cl, b0 + n1) - p;
        const glm::vec3 gap = glm::max(glm::max(blo, -bhi), glm::vec3(0.0f));
        const glm::vec3 front = glm::max(normal * blo, normal * bhi);
        if (glm::dot(gap, gap) > 1.001f * s2 || front.x + front.y + front.z < -1e-3f * hc) continue;
        const Brick& b = brick(C, l, b0);
        if (b.same == 1.0f) continue;  // lit through: no blocker
        // The brick's nodes within s of p in front of its plane, 64 at a time.
        BrickQuery q;
        for (int i = 0; i < kBrickEdge; ++i) {
          // Past the lattice's end (outside the box too): its last node.
          q.X[i] = cl.x[size_t(std::min(b0.x + i, cl.grid.dims.x - 1))];
          q.Y[i] = cl.y[size_t(std::min(b0.y + i, cl.grid.dims.y - 1))];
          q.Z[i] = cl.z[size_t(std::min(b0.z + i, cl.grid.dims.z - 1))];
        }
        q.p[0] = p.x, q.p[1] = p.y, q.p[2] = p.z;
        q.n[0] = normal.x, q.n[1] = normal.y, q.n[2] = normal.z;
        q.s2 = s2, q.eps = 1e-4f * hc;
        q.box = brick_box_mask(n0.x, n0.y, n0.z, n1.x, n1.y, n1.z);
        const uint64_t near = brick_node_mask(q);
        reads += uint64_t(__builtin_popcountll(near));
        f.all_lit = f.all_lit && !(near & ~b.lit);
        // The nodes in shadow with a blocker, in the order of their index.
        for (uint64_t m = near & b.blocked; m; m &= m - 1) {
          const int i = __builtin_ctzll(m);
          const glm::ivec3 n = b0 + glm::ivec3(i & 3, (i >> 2) & 3, i >> 4);
          const glm::vec3 dx = position(cl, n) - p;
          const float tb = b.t[i];
          // The node's blocker, seen from P: at axis distance a + tb, off
          // the axis by the node's offset shrunk towards the light.
          const float a = glm::dot(dx, u);
          const float lateral = glm::length(dx - a * u);
          const float dn = glm::length(toc - dx);
          const float tau = a + tb;
          if (!(tau > 0.0f) || !(tau < d)) continue;
          if (lateral * std::max(0.0f, 1.0f - tb / dn) > R * tau / d) continue;
          const float g = 1.0f - glm::dot(dx, dx) / s2;
          const double wt = double(g) * double(g);
          f.tau_sum += wt * tau, f.weight_sum += wt, ++f.blockers;
        }
      }
  search_reads_ += reads;
  ++searches_;
  return f;
}

PenumbraMesh::Estimate PenumbraMesh::estimate(const SurfacePoint& sp, int l,
                                              RayCounters& rc) const {
  return estimate(sp, l, NAN, rc);
}

PenumbraMesh::Estimate PenumbraMesh::estimate(const SurfacePoint& sp, int l, float T_ray,
                                              RayCounters& rc, const Search* shared) const {
  Estimate e;
  float T_own = 0.0f;
  if (prepare(sp, l, T_ray, rc, shared, e, T_own)) {
    const SurfacePoint* p = &sp;
    Estimate* pe = &e;
    interpolate(1, &p, &T_own, &pe, l, rc);
  }
  return e;
}

bool PenumbraMesh::prepare(const SurfacePoint& sp, int l, float T_ray, RayCounters& rc,
                           const Search* shared, Estimate& e, float& T_own, float cosine,
                           float t_blocker) const {
  const float R = radius_[size_t(l)];
  if (!(R > 0.0f)) {
    // rt's operations exactly (as AreaLights' radius 0): cosine times S.
    const glm::vec3 c = scene_.lights[size_t(l)].position;
    e.visibility =
        T_ray == T_ray ? glm::dot(sp.n, glm::normalize(c - sp.p)) * T_ray : point_term(sp, l, rc);
    e.cosine = 1.0f;
    return false;
  }
  e.cosine = cosine == cosine ? cosine : mean_cosine(sp, l);
  if (!(e.cosine > 0.0f)) {
    e.path = Path::Lit;  // the light is wholly behind the surface: no term
    return false;
  }
  const glm::vec3 c = scene_.lights[size_t(l)].position;
  const glm::vec3 toc = c - sp.p;
  const float d = glm::length(toc);

  // P's own ray to the centre: its blocker, and the hard shadow's value
  // (its origin made only for the rays traced here: most points come with
  // both from their block's packets).
  T_own = T_ray;
  if (!(T_own == T_own)) T_own = kernel_.transmittance(own_origin(sp, c), c), ++rc.shadow;
  // kt > 0 surfaces leave T > 0: T = 0 is an opaque blocker, found again
  // by a closest-hit ray for its distance (rare: the shadowed points alone).
  const float t_own = T_own > 0.0f             ? INFINITY
                      : t_blocker == t_blocker ? t_blocker
                                               : kernel_.opaque_blocker(own_origin(sp, c), c, 0.0f);

  // The blocker search around P (or the one its pixel block shares).
  const Search found = shared ? *shared : search(sp.p, sp.n, l);
  double tau_sum = found.tau_sum, weight_sum = found.weight_sum;
  e.blockers = found.blockers;
  const bool all_lit = found.all_lit;
  if (t_own < INFINITY) tau_sum += double(t_own), weight_sum += 1.0, ++e.blockers;

  if (e.blockers == 0 && T_own == 1.0f && all_lit) {
    e.path = Path::Lit;
    e.visibility = 1.0f;
    return false;
  }
  float r = kTransparentRadius * float(levels_[0].grid.h);
  if (e.blockers > 0) {
    e.tau = float(tau_sum / weight_sum);
    const float w = R * e.tau / std::max(d - e.tau, 0.05f * d);
    r = std::min(kKernel * w, kKernel * kWidestPenumbra * R);
  }
  if (r < kHardBelow * float(levels_[0].grid.h)) {
    e.path = Path::Hard;
    e.visibility = T_own;
    return false;
  }
  e.path = Path::Interpolated;
  e.radius = r;
  e.level = level_for(r, kRatio);
  return true;
}

void PenumbraMesh::visibility(const Tracer&, const SurfacePoint& sp, int, const uint8_t* need,
                              float* S, RayCounters& rc) const {
  estimate_block(&sp, 1, need, S, rc, false, false);
}

void PenumbraMesh::visibility16(const Tracer& tracer, const SurfacePoint* sp, int n,
                                const uint8_t* need, float* S, RayCounters& rc) const {
  // P's own rays as rt's packets (one per light).
  tracer.shadow_rays16(sp, n, need, S, rc);
  estimate_block(sp, n, need, S, rc, true, shared_work_);
}

void PenumbraMesh::visibility_batch(const Tracer& tracer, const SurfacePoint* sp, int n, int,
                                    const uint8_t* need, float* S, RayCounters& rc) const {
  // Their own rays in packets too: the same rays as each point's alone.
  tracer.shadow_rays16(sp, n, need, S, rc);
  estimate_block(sp, n, need, S, rc, true, shared_work_);
}

void PenumbraMesh::share_searches(const SurfacePoint* sp, int n, int l, Search* found,
                                  int* of) const {
  const float near = kShareSpread * (kSearch * radius_[size_t(l)]);
  // The points of cluster c (bit k of members[c]) pass if they lie within
  // `near` of their centroid, their normals within kShareCos of their mean.
  auto passes = [&](uint32_t members, glm::vec3& centre, glm::vec3& normal) {
    centre = normal = glm::vec3(0.0f);
    int m = 0;
    for (uint32_t b = members; b; b &= b - 1, ++m) {
      const int k = __builtin_ctz(b);
      centre += sp[k].p, normal += sp[k].n;
    }
    centre /= float(m);
    const float len = glm::length(normal);
    normal = len > 0.0f ? normal / len : sp[__builtin_ctz(members)].n;
    for (uint32_t b = members; b; b &= b - 1) {
      const int k = __builtin_ctz(b);
      if (glm::length(sp[k].p - centre) > near || glm::dot(sp[k].n, normal) < kShareCos)
        return false;
    }
    return true;
  };
  glm::vec3 centre, normal;
  const uint32_t all = (1u << n) - 1u;
  if (passes(all, centre, normal)) {
    found[0] = search(centre, normal, l);
    std::fill(of, of + n, 0);
    return;
  }
  // Greedy, in point order: a point joins the first cluster whose first
  // point lies within `near` and faces within kShareCos of it.
  int first[16], nc = 0;
  uint32_t members[16] = {};
  for (int k = 0; k < n; ++k) {
    int c = 0;
    for (; c < nc; ++c) {
      const glm::vec3 d = sp[k].p - sp[first[c]].p;
      if (glm::dot(d, d) <= near * near && glm::dot(sp[k].n, sp[first[c]].n) >= kShareCos) break;
    }
    if (c == nc) first[nc++] = k;
    members[c] |= 1u << k;
  }
  int used = 0;
  for (int c = 0; c < nc; ++c) {
    if (__builtin_popcount(members[c]) < 2 || !passes(members[c], centre, normal)) continue;
    found[used] = search(centre, normal, l);
    for (uint32_t b = members[c]; b; b &= b - 1) of[__builtin_ctz(b)] = used;
    ++used;
  }
}

void PenumbraMesh::estimate_block(const SurfacePoint* sp, int n, const uint8_t* need, float* S,
                                  RayCounters& rc, bool block, bool share_work) const {
  const size_t nl = scene_.lights.size();
  PathCounts& paths = paths_.local();
  // A block on one smooth surface shares one blocker search, made at its
  // centroid: its points lie within a small part of the search radius of
  // each other, and the search's weights are smooth in the centre. (A batch
  // of secondary hits too: a flat mirror's reflections of one pixel block
  // lie as close; scattered ones fail the test.) A block that fails as a
  // whole (it spans a depth step, or lies far off where its pixels are wide
  // apart) shares by clusters that pass the same test.
  for (size_t l = 0; l < nl; ++l) {
    Search found[16];
    int of[16];  // point k's search: found[of[k]], -1: its own
    std::fill(of, of + 16, -1);
    bool any = false;
    for (int k = 0; k < n; ++k) any = any || need[size_t(k) * nl + l];
    if (share_work && n > 1 && any && radius_[l] > 0.0f) share_searches(sp, n, int(l), found, of);
    // Each point's radius and level first, then rule (2) for the points of
    // one level together: their balls overlap, so their candidate nodes are
    // found once and their segment rays go node by node, 16 to a packet.
    Estimate est[16];
    float T_own[16], cosine[16];
    std::fill(cosine, cosine + 16, NAN);
    if (radius_[l] > 0.0f) mean_cosines(sp, n, int(l), cosine);
    // The shadowed points' own blockers (prepare's closest hits) in one
    // packet: the points whose own ray found an opaque surface.
    float t_blocker[16];
    std::fill(t_blocker, t_blocker + 16, NAN);
    if (block && radius_[l] > 0.0f && n > 1) {
      const glm::vec3 c = scene_.lights[l].position;
      alignas(64) int valid[16] = {};
      glm::vec3 org[16];
      bool shadowed = false;
      for (int k = 0; k < n; ++k) {
        const size_t i = size_t(k) * nl + l;
        if (!need[i] || !(cosine[k] > 0.0f) || S[i] > 0.0f) continue;
        org[k] = own_origin(sp[k], c);
        valid[k] = -1, shadowed = true;
      }
      if (shadowed) {
        float t[16];
        kernel_.opaque_blockers16(valid, org, c, 0.0f, t);
        for (int k = 0; k < n; ++k)
          if (valid[k]) t_blocker[k] = t[k];
      }
    }
    int todo[16], nt = 0;
    for (int k = 0; k < n; ++k) {
      const size_t i = size_t(k) * nl + l;
      if (need[i] &&
          prepare(sp[k], int(l), block ? S[i] : NAN, rc, of[k] >= 0 ? &found[of[k]] : nullptr,
                  est[k], T_own[k], cosine[k], t_blocker[k]))
        todo[nt++] = k;
    }
    while (nt > 0) {
      const int L = est[todo[0]].level;
      const SurfacePoint* gp[16];
      Estimate* ge[16];
      float gT[16];
      int g = 0, rest = 0;
      for (int j = 0; j < nt; ++j) {
        const int k = todo[j];
        if (est[k].level == L)
          gp[g] = &sp[k], ge[g] = &est[k], gT[g++] = T_own[k];
        else
          todo[rest++] = k;
      }
      interpolate(g, gp, gT, ge, int(l), rc, share_work);
      nt = rest;
    }
    for (int k = 0; k < n; ++k) {
      const size_t i = size_t(k) * nl + l;
      if (!need[i]) continue;
      const Estimate& e = est[k];
      ++paths[size_t(e.path)];
      S[i] = e.path == Path::Point ? e.visibility : e.cosine * e.visibility;
    }
  }
}

nlohmann::json PenumbraMesh::stats() const {
  PathCounts sum{};
  paths_.combine_each([&](const PathCounts& c) {
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += c[i];
  });
  const char* names[] = {"point_light", "lit", "hard", "interpolated", "uniform", "empty_set"};
  nlohmann::json points;
  for (size_t i = 0; i < sum.size(); ++i) points[names[i]] = sum[i];
  nlohmann::json steps = nlohmann::json::array();
  for (const Level& lv : levels_) steps.push_back(lv.grid.h);
  return {{"penumbra", "light"},
          {"level_steps", steps},
          {"points", points},
          {"segment_tests", segment_tests_.load()},
          {"segment_tests_shared", segment_tests_shared_.load()},
          {"segment_tests_in_streams", segment_tests_streamed_.load()},
          // Points near a cluster's first but out of its sight: their own rays.
          {"segment_sharing_refused", share_refused_.load()},
          {"search_node_reads", search_reads_.load()},
          {"blocker_searches", searches_.load()},
          {"bricks", bricks_.load()},
          {"node_queries", node_queries_.load()},
          // The fixed method's names for what the bench reports: nodes
          // computed (whole bricks, every level), all of them on demand.
          {"nodes_touched", node_queries_.load()},
          {"node_rays", node_queries_.load()},
          {"mask_bytes", 0},
          {"bytes", bricks_.load() * sizeof(Brick)},
          {"blocker_distances", host_distances_ ? "host rays" : "module"},
          {"host_blocker_rays", host_blocker_rays_.load()}};
}

}  // namespace lmm
