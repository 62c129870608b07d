// Whitted shading and shadow transmittance on Embree (see tracer.h).
#include "pipeline/tracer.h"

#include <cmath>

#include <glm/geometric.hpp>

#include "pipeline/ray_offset.h"

namespace lmm {

namespace {

RTCRayHit make_rayhit(glm::vec3 org, glm::vec3 dir, float tfar) {
  RTCRayHit rh;
  rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
  rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = tfar;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) { return glm::dot(ng, dir) >= 0.0f ? ng : -ng; }

class ShadowRayVisibility final : public LightVisibility {
 public:
  float visibility(const Tracer& t, const SurfacePoint& sp, int light, int,
                   RayCounters& rc) const override {
    return t.shadow_ray(sp, light, rc);
  }
};

const ShadowRayVisibility kShadowRays;

}  // namespace

Tracer::Tracer(const Scene& scene, const EmbreeScene& es, const LightVisibility* vis)
    : scene_(scene), es_(es), vis_(vis ? vis : &kShadowRays) {}

SurfacePoint Tracer::surface_point(const RayHitRecord& h, glm::vec3 dir) const {
  const Object& o = scene_.objects[h.object];
  const glm::u32vec3 tri = o.triangles[h.prim];
  const glm::vec3 a = o.positions[tri[0]], b = o.positions[tri[1]], c = o.positions[tri[2]];
  SurfacePoint sp;
  sp.object = h.object, sp.prim = h.prim;
  double u = h.u, v = h.v, w = 1.0 - u - v;
  sp.p = glm::vec3(w * glm::dvec3(a) + u * glm::dvec3(b) + v * glm::dvec3(c));
  sp.ng = glm::normalize(glm::cross(b - a, c - a));
  sp.scale = std::max({max_abs(a), max_abs(b), max_abs(c)});
  glm::vec3 n = sp.ng;
  if (o.smooth) {
    glm::vec3 na = o.vertex_normals[tri[0]], nb = o.vertex_normals[tri[1]],
              nc = o.vertex_normals[tri[2]];
    glm::vec3 ns = float(w) * na + float(u) * nb + float(v) * nc;
    float l = glm::length(ns);
    if (l > 1e-12f && std::isfinite(l)) n = ns / l;
  }
  sp.n = glm::dot(n, dir) < 0.0f ? n : -n;
  return sp;
}

float Tracer::transmittance(glm::vec3 from, glm::vec3 to, RayCounters& rc) const {
  glm::vec3 d = to - from;
  float dist = glm::length(d);
  if (!(dist > 0.0f)) return 1.0f;
  d /= dist;
  float tfar = shadow_tfar(from, to, dist);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = make_rayhit(from, d, tfar);
  ++rc.shadow;
  rtcOccluded1(es_.all(), &ctx, &rh.ray);
  if (rh.ray.tfar < 0.0f) return 0.0f;  // an opaque surface blocks the light
  RTCScene glass = es_.transparent();
  if (!glass) return 1.0f;
  // Walk the transparent surfaces one hit at a time; each one crossed
  // multiplies its kt. The walk restarts just past each hit, in the same
  // scale-aware way as every other secondary ray.
  float T = 1.0f;
  glm::vec3 o = from;
  for (int step = 0; step < 1024 && T > 0.0f; ++step) {
    float remaining = shadow_tfar(o, to, glm::length(to - o));
    RTCRayHit r = make_rayhit(o, d, remaining);
    rtcInitIntersectContext(&ctx);
    ++rc.shadow_transparent;
    rtcIntersect1(glass, &ctx, &r);
    if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    unsigned obj = es_.transparent_object(r.hit.geomID);
    T *= scene_.materials[scene_.objects[obj].material].kt;
    RayHitRecord h{r.ray.tfar, obj, r.hit.primID, r.hit.u, r.hit.v};
    SurfacePoint sp = surface_point(h, d);
    o = offset_origin(sp.p, side(sp.ng, d), std::max(sp.scale, max_abs(sp.p)));
  }
  return T;
}

float Tracer::shadow_ray(const SurfacePoint& sp, int light, RayCounters& rc) const {
  glm::vec3 lp = scene_.lights[light].position;
  glm::vec3 org = offset_origin(sp.p, side(sp.ng, lp - sp.p), std::max(sp.scale, max_abs(sp.p)));
  return transmittance(org, lp, rc);
}

glm::vec3 Tracer::trace(glm::vec3 org, glm::vec3 dir, int depth, RayCounters& rc) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = make_rayhit(org, dir, INFINITY);
  rtcIntersect1(es_.all(), &ctx, &rh);
  RayHitRecord h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
    h = {rh.ray.tfar, rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v};
  return shade(org, dir, h, depth, rc);
}

glm::vec3 Tracer::shade(glm::vec3, glm::vec3 dir, const RayHitRecord& h, int depth,
                        RayCounters& rc) const {
  if (!h.hit()) return scene_.background;
  const SurfacePoint sp = surface_point(h, dir);
  const Material& m = scene_.materials[scene_.objects[h.object].material];
  const float scale = std::max(sp.scale, max_abs(sp.p));

  glm::vec3 color = m.ka * m.kd * scene_.ambient;
  if (m.kd != glm::vec3(0.0f)) {
    for (int l = 0; l < int(scene_.lights.size()); ++l) {
      const PointLight& light = scene_.lights[l];
      glm::vec3 L = light.position - sp.p;
      float len = glm::length(L);
      if (!(len > 0.0f)) continue;
      float cosine = glm::dot(sp.n, L / len);
      if (cosine <= 0.0f) continue;
      float S = vis_->visibility(*this, sp, l, depth, rc);
      if (S > 0.0f) color += m.kd * light.intensity * (cosine * S);
    }
  }
  if (depth >= scene_.max_depth) return color;

  const float cos_i = -glm::dot(dir, sp.n);  // >= 0: n faces the ray
  const glm::vec3 mirror = glm::normalize(dir + 2.0f * cos_i * sp.n);
  if (m.ks != glm::vec3(0.0f)) {
    ++rc.reflection;
    glm::vec3 o = offset_origin(sp.p, side(sp.ng, mirror), scale);
    color += m.ks * trace(o, mirror, depth + 1, rc);
  }
  if (m.kt > 0.0f) {
    // Entering when the ray meets the outside (the side the winding's normal
    // points to): transparent meshes are closed and wound CCW from outside.
    bool entering = glm::dot(dir, sp.ng) < 0.0f;
    float eta = entering ? 1.0f / m.ior : m.ior;
    float k = 1.0f - eta * eta * (1.0f - cos_i * cos_i);
    glm::vec3 t = k < 0.0f ? mirror  // total internal reflection
                           : glm::normalize(eta * dir + (eta * cos_i - std::sqrt(k)) * sp.n);
    ++rc.refraction;
    glm::vec3 o = offset_origin(sp.p, side(sp.ng, t), scale);
    color += m.kt * trace(o, t, depth + 1, rc);
  }
  return color;
}

}  // namespace lmm
