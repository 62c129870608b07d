// Whitted shading and shadow transmittance on Embree (see tracer.h).
#include "pipeline/tracer.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <vector>

#include "core/ray_offset.h"
#include "pipeline/ray_weight.h"

namespace lmm {

namespace {

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) {
  return glm::dot(ng, dir) >= 0.0f ? ng : -ng;
}

class ShadowRayVisibility final : public LightVisibility {
 public:
  void visibility(const Tracer& t, const SurfacePoint& sp, int, const uint8_t* need, float* S,
                  RayCounters& rc) const override {
    for (int l = 0; l < int(t.scene().lights.size()); ++l)
      if (need[l]) S[l] = t.shadow_ray(sp, l, rc);
  }
  void visibility16(const Tracer& t, const SurfacePoint* sp, int n, const uint8_t* need, float* S,
                    RayCounters& rc) const override {
    t.shadow_rays16(sp, n, need, S, rc);
  }
};

// Lights per shaded point kept on the stack; more go to the heap.
constexpr int kStackLights = 16;

const ShadowRayVisibility kShadowRays;

}  // namespace

void LightVisibility::visibility16(const Tracer& t, const SurfacePoint* sp, int n,
                                   const uint8_t* need, float* S, RayCounters& rc) const {
  const size_t nl = t.scene().lights.size();
  for (int k = 0; k < n; ++k) {
    const uint8_t* nk = need + size_t(k) * nl;
    if (std::any_of(nk, nk + nl, [](uint8_t v) { return v != 0; }))
      visibility(t, sp[k], 0, nk, S + size_t(k) * nl, rc);
  }
}

void LightVisibility::visibility_batch(const Tracer& t, const SurfacePoint* sp, int n, int depth,
                                       const uint8_t* need, float* S, RayCounters& rc) const {
  const size_t nl = t.scene().lights.size();
  for (int k = 0; k < n; ++k)
    visibility(t, sp[k], depth, need + size_t(k) * nl, S + size_t(k) * nl, rc);
}

std::vector<KernelObject> kernel_objects(const Scene& scene) {
  std::vector<KernelObject> out;
  for (const Object& o : scene.objects)
    out.push_back({o.positions.data(), o.positions.size(), o.triangles.data(), o.triangles.size(),
                   scene.materials[o.material].kt});
  return out;
}

Tracer::Tracer(const Scene& scene, const EmbreeKernel& kernel, const LightVisibility* vis)
    : scene_(scene), k_(kernel), vis_(vis ? vis : &kShadowRays) {
  cosine_in_S_ = vis_->includes_cosine();
  for (int l = 0; l < int(scene.lights.size()); ++l)
    front_margin_.push_back(-vis_->front_margin(l));
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    const Material& m = scene.material_of(o);
    shading_.push_back({m.kd, m.ka * m.kd * scene.ambient, m.kd != glm::vec3(0.0f),
                        scene.max_depth > 0 && m.spawns_rays()});
  }
}

HitSurface Tracer::hit_surface(const RayHitRecord& h, glm::vec3 dir) const {
  const Object& o = scene_.objects[h.object];
  const KernelHitPoint kh = k_.hit_point(h.object, h.prim, h.u, h.v);
  glm::vec3 n = kh.ng;
  if (o.smooth) {
    const glm::u32vec3 tri = o.triangles[h.prim];
    float u = h.u, v = h.v, w = 1.0f - u - v;
    glm::vec3 ns =
        w * o.vertex_normals[tri[0]] + u * o.vertex_normals[tri[1]] + v * o.vertex_normals[tri[2]];
    float l = glm::length(ns);
    if (l > 1e-12f && std::isfinite(l)) n = ns / l;
  }
  HitSurface s;
  s.p = kh.p, s.ng = kh.ng;
  s.n = glm::dot(n, dir) < 0.0f ? n : -n;
  s.scale = glm::dot(kh.ng, dir) < 0.0f ? kh.scale : -kh.scale;  // ngf = ng or -ng
  s.object = h.object;
  return s;
}

SurfacePoint Tracer::surface_point(const RayHitRecord& h, glm::vec3 dir) const {
  return surface_point(hit_surface(h, dir));
}

float Tracer::shadow_ray(const SurfacePoint& sp, int light, RayCounters& rc) const {
  glm::vec3 lp = scene_.lights[light].position;
  glm::vec3 org = offset_origin(sp.p, side(sp.ng, lp - sp.p), sp.scale);
  ++rc.shadow;
  return k_.transmittance(org, lp);
}

RayHitRecord Tracer::closest_hit(glm::vec3 org, glm::vec3 dir) const {
  RTCRayHit rh;
  rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
  rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
  rh.ray.tnear = 0.0f, rh.ray.tfar = INFINITY, rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu, rh.ray.id = 0, rh.ray.flags = 0;
  rh.hit.geomID = rh.hit.primID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  k_.intersect1(rh);
  RayHitRecord h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
    h = {rh.ray.tfar, rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v};
  return h;
}

void Tracer::closest_hits16(glm::vec3 org, const glm::vec3* dir, const int* valid,
                            RayHitRecord* out) const {
  alignas(64) int mask[16];
  alignas(64) RTCRayHit16 rh;
  for (int k = 0; k < 16; ++k) {
    mask[k] = valid[k];
    rh.ray.org_x[k] = org.x, rh.ray.org_y[k] = org.y, rh.ray.org_z[k] = org.z;
    rh.ray.dir_x[k] = dir[k].x, rh.ray.dir_y[k] = dir[k].y, rh.ray.dir_z[k] = dir[k].z;
    rh.ray.tnear[k] = 0.0f, rh.ray.tfar[k] = INFINITY, rh.ray.time[k] = 0.0f;
    rh.ray.mask[k] = 0xFFFFFFFFu, rh.ray.id[k] = unsigned(k), rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = rh.hit.primID[k] = rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(mask, k_.all(), &ctx, &rh);
  for (int k = 0; k < 16; ++k)
    out[k] = !mask[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID
                 ? RayHitRecord{}
                 : RayHitRecord{rh.ray.tfar[k], rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k],
                                rh.hit.v[k]};
}

glm::vec3 Tracer::trace(glm::vec3 org, glm::vec3 dir, int depth, RayCounters& rc,
                        float weight) const {
  return shade(org, dir, closest_hit(org, dir), depth, rc, -1, weight);
}

glm::vec3 Tracer::shade(glm::vec3, glm::vec3 dir, const RayHitRecord& h, int depth, RayCounters& rc,
                        int64_t pixel, float weight) const {
  if (!h.hit()) return scene_.background;
  SurfacePoint sp = surface_point(h, dir);
  sp.pixel = pixel;
  const size_t nl = scene_.lights.size();
  uint8_t need_small[kStackLights];
  float S_small[kStackLights];
  std::vector<uint8_t> need_big;
  std::vector<float> S_big;
  uint8_t* need = need_small;
  float* S = S_small;
  if (nl > size_t(kStackLights)) {
    need_big.resize(nl), S_big.resize(nl);
    need = need_big.data(), S = S_big.data();
  }
  if (lights_needed(sp, need) > 0) vis_->visibility(*this, sp, depth, need, S, rc);
  return shade_point(sp, dir, depth, need, S, rc, weight);
}

Tracer::Secondary Tracer::secondary_rays(const SurfacePoint& sp, glm::vec3 dir) const {
  const Material& m = scene_.material_of(sp.object);
  Secondary s;
  if (!m.spawns_rays()) return s;            // the usual case
  const float cos_i = -glm::dot(dir, sp.n);  // >= 0: n faces the ray
  const glm::vec3 mirror = glm::normalize(dir + 2.0f * cos_i * sp.n);
  if (m.ks != glm::vec3(0.0f)) {
    s.reflect = true;
    s.reflect_org = offset_origin(sp.p, side(sp.ng, mirror), sp.scale), s.reflect_dir = mirror;
  }
  if (m.kt > 0.0f) {
    // Entering when the ray meets the outside (the side the winding's normal
    // points to): transparent meshes are closed and wound CCW from outside.
    bool entering = glm::dot(dir, sp.ng) < 0.0f;
    float eta = entering ? 1.0f / m.ior : m.ior;
    float k = 1.0f - eta * eta * (1.0f - cos_i * cos_i);
    glm::vec3 t = k < 0.0f ? mirror  // total internal reflection
                           : glm::normalize(eta * dir + (eta * cos_i - std::sqrt(k)) * sp.n);
    s.refract = true;
    s.refract_org = offset_origin(sp.p, side(sp.ng, t), sp.scale), s.refract_dir = t;
  }
  return s;
}

glm::vec3 Tracer::shade_point(const SurfacePoint& sp, glm::vec3 dir, int depth, const uint8_t* need,
                              const float* S, RayCounters& rc, float weight) const {
  glm::vec3 color = local_term(sp, need, S);
  if (depth >= scene_.max_depth) return color;
  const Material& m = scene_.material_of(sp.object);
  const Secondary s = secondary_rays(sp, dir);
  const float wr = reflect_weight(weight, m), wt = refract_weight(weight, m);
  if (s.reflect && wr >= kMinRayWeight) {
    ++rc.reflection;
    color += m.ks * trace(s.reflect_org, s.reflect_dir, depth + 1, rc, wr);
  }
  if (s.refract && wt >= kMinRayWeight) {
    ++rc.refraction;
    color += m.kt * trace(s.refract_org, s.refract_dir, depth + 1, rc, wt);
  }
  return color;
}

void Tracer::shadow_rays16(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                           RayCounters& rc) const {
  const size_t nl = scene_.lights.size();
  for (size_t l = 0; l < nl; ++l) {
    const glm::vec3 lp = scene_.lights[l].position;
    alignas(64) int valid[16];
    alignas(64) RTCRay16 r;
    alignas(64) float T[16];
    int first = -1, active = 0;
    for (int k = 0; k < 16; ++k) {
      valid[k] = 0;
      if (k < count && need[k * nl + l]) {
        if (first < 0) first = k;
        valid[k] = -1;
        ++active;
      }
    }
    if (!active) continue;
    for (int k = 0; k < 16; ++k) {
      // Masked lanes copy an active lane: Debian's Embree asserts on garbage.
      const SurfacePoint& p = sp[valid[k] ? k : first];
      glm::vec3 org = offset_origin(p.p, side(p.ng, lp - p.p), p.scale);
      glm::vec3 d = lp - org;
      float dist = glm::length(d);
      if (!(dist > 0.0f)) dist = 1.0f, d = glm::vec3(0, 0, dist), valid[k] = 0;
      d /= dist;
      r.org_x[k] = org.x, r.org_y[k] = org.y, r.org_z[k] = org.z;
      r.dir_x[k] = d.x, r.dir_y[k] = d.y, r.dir_z[k] = d.z;
      r.tnear[k] = 0.0f, r.tfar[k] = shadow_tfar(org, lp, dist), r.time[k] = 0.0f;
      r.mask[k] = 0xFFFFFFFFu, r.flags[k] = 0;
    }
    k_.occluded16(valid, r, /*see_transparent=*/false, /*coherent=*/true, T);
    rc.shadow += uint64_t(active);
    for (int k = 0; k < count; ++k)
      if (need[k * nl + l]) S[k * nl + l] = valid[k] ? T[k] : 1.0f;
  }
}

}  // namespace lmm
