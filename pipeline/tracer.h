// Whitted shading (shared/scene-format.md, method `rt`): the local term with
// shadow-ray transmittance S_l, mirror reflection and refraction with total
// internal reflection, recursion to max_depth. How S_l is obtained at a shaded
// point is a policy (LightVisibility): one shadow ray for `rt`, the light-mesh
// interpolation for `lmm`.
#pragma once
#include <cmath>
#include <cstdint>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <vector>

#include "core/embree/embree_kernel.h"
#include "core/scene.h"

namespace lmm {

// Rays by kind, counted per thread and summed at the end of a stage.
struct RayCounters {
  uint64_t primary = 0, shadow = 0, reflection = 0, refraction = 0;
  uint64_t segment = 0;      // light-mesh segment tests V(P, x)
  uint64_t area_shadow = 0;  // method area: shadow rays to the lights' sample points
  RayCounters& operator+=(const RayCounters& o) {
    primary += o.primary, shadow += o.shadow, area_shadow += o.area_shadow;
    reflection += o.reflection, refraction += o.refraction, segment += o.segment;
    return *this;
  }
};

// The closest hit of a ray, as the camera.depth stage stores it per pixel.
struct RayHitRecord {
  float t = 0;
  uint32_t object = UINT32_MAX;  // UINT32_MAX: the ray hit nothing
  uint32_t prim = 0;
  float u = 0, v = 0;
  bool hit() const { return object != UINT32_MAX; }
};

// A shaded point, rebuilt from a hit record.
struct SurfacePoint {
  glm::vec3 p;    // on the triangle, from barycentrics in double
  glm::vec3 ng;   // unit geometric normal from the winding, (v1-v0)x(v2-v0)
  glm::vec3 ngf;  // ng turned to face the incoming ray (the side rays leave from)
  glm::vec3 n;    // unit shading normal, turned to face the incoming ray
  float scale;    // largest |coordinate| of the triangle: sets ray offsets
  uint32_t object;
  int64_t pixel = -1;  // primary hits: the pixel's slot in the HitBuffer (index()); -1 deeper down
};

// A primary hit's SurfacePoint, as the camera.depth stage stores it per pixel
// (in its HitBuffer) so that later stages need neither the mesh, nor the ray,
// nor the hit record: the normals already turned to face the camera ray.
struct HitSurface {
  glm::vec3 p;                   // SurfacePoint::p
  glm::vec3 ng;                  // SurfacePoint::ng
  glm::vec3 n;                   // SurfacePoint::n
  float scale;                   // SurfacePoint::scale, its sign bit set when ngf = -ng
  uint32_t object = UINT32_MAX;  // SurfacePoint::object; UINT32_MAX: no hit
  bool hit() const { return object != UINT32_MAX; }
};

// What shading reads of an object's material per point (the local term, the
// lights needed, whether rays are spawned), gathered once per Tracer: one
// load per point instead of two dependent lookups.
struct ObjectShading {
  glm::vec3 kd;       // Material::kd
  glm::vec3 ambient;  // the local term's first part, m.ka * m.kd * scene.ambient
  bool lit;           // kd != 0: the point needs S_l of the lights in front
  bool spawns;        // Material::spawns_rays() and max_depth > 0
};

class Tracer;

// S_l at a shaded point for every light l with need[l] != 0 (the lights in
// front of the surface, θ = 1), written to S[l]. One call per shaded point, so
// work shared by all lights (the light-mesh interpolation set) is done once.
class LightVisibility {
 public:
  virtual ~LightVisibility() = default;
  virtual void visibility(const Tracer& tracer, const SurfacePoint& sp, int depth,
                          const uint8_t* need, float* S, RayCounters& rc) const = 0;
  // The same for the n <= 16 primary hits of a pixel block; need and S are
  // [point][light]. The default asks visibility() point by point.
  virtual void visibility16(const Tracer& tracer, const SurfacePoint* sp, int n,
                            const uint8_t* need, float* S, RayCounters& rc) const;
  // The same for n <= 16 reflection or refraction hits at recursion depth
  // `depth`, each with the S visibility() gives it; the default asks
  // visibility() point by point. A policy whose batches cost less says so
  // with batches_secondaries(): shade then traces a block's reflection and
  // refraction rays breadth first (pipeline/shade_block.h) to fill them.
  virtual void visibility_batch(const Tracer& tracer, const SurfacePoint* sp, int n, int depth,
                                const uint8_t* need, float* S, RayCounters& rc) const;
  virtual bool batches_secondaries() const { return false; }
  // true: S_l already holds the cosine factor of the light's diffuse term
  // (an area light's cosine varies over the light; the term is their mean).
  virtual bool includes_cosine() const { return false; }
  // A light is needed where n.(light - p) > -front_margin: an area light of
  // radius R lights a point whose tangent plane cuts it.
  virtual float front_margin(int /*light*/) const { return 0.0f; }
};

// The kernel's view of the scene's objects (pointers into `scene`).
std::vector<KernelObject> kernel_objects(const Scene& scene);

class Tracer {
 public:
  Tracer(const Scene& scene, const EmbreeKernel& kernel, const LightVisibility* vis = nullptr);

  // Radiance of a ray (org, dir) at recursion depth `depth` whose closest hit is `h`.
  // `pixel` identifies a camera pixel's primary hit (-1 otherwise).
  glm::vec3 shade(glm::vec3 org, glm::vec3 dir, const RayHitRecord& h, int depth, RayCounters& rc,
                  int64_t pixel = -1, float weight = 1.0f) const;
  // The local term with S_l given, then reflection and refraction.
  // `weight`: the product of ks (largest channel) and kt along the path to
  // sp; a branch whose weight would fall below kMinRayWeight is not traced.
  glm::vec3 shade_point(const SurfacePoint& sp, glm::vec3 dir, int depth, const uint8_t* need,
                        const float* S, RayCounters& rc, float weight = 1.0f) const;
  // The local term alone (ambient + diffuse with S_l given).
  glm::vec3 local_term(const SurfacePoint& sp, const uint8_t* need, const float* S) const;
  // The reflection and refraction rays shade_point traces at sp, hit from
  // direction dir (when depth < max_depth): origins already offset.
  struct Secondary {
    bool reflect = false, refract = false;
    glm::vec3 reflect_org{0.0f}, reflect_dir{0.0f}, refract_org{0.0f}, refract_dir{0.0f};
  };
  Secondary secondary_rays(const SurfacePoint& sp, glm::vec3 dir) const;
  // The shadow rays of `rt` for up to 16 coherent points (a 4x4 pixel block)
  // as 16-wide packets, one per light: need and S are [point][light].
  void shadow_rays16(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                     RayCounters& rc) const;
  // S_l of up to 16 coherent primary hits by this tracer's visibility policy
  // (rt: shadow_rays16).
  void block_visibility(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                        RayCounters& rc) const {
    vis_->visibility16(*this, sp, count, need, S, rc);
  }
  // The visibility policy (rt's shadow rays unless another was given).
  const LightVisibility& policy() const { return *vis_; }
  // The closest hit of one ray (no hit: RayHitRecord::hit() is false).
  RayHitRecord closest_hit(glm::vec3 org, glm::vec3 dir) const;
  // The closest hits of 16 rays from `org` along dir[16], as one coherent
  // packet (camera.depth's pixel blocks, a pixel's sub-samples). Lanes with
  // valid[k] == 0 are not traced and get no hit; their dir must still be a
  // real direction (Debian's Embree asserts on garbage in masked-off lanes).
  void closest_hits16(glm::vec3 org, const glm::vec3* dir, const int* valid,
                      RayHitRecord* out) const;
  // Finds the closest hit, then shades it.
  glm::vec3 trace(glm::vec3 org, glm::vec3 dir, int depth, RayCounters& rc,
                  float weight = 1.0f) const;

  SurfacePoint surface_point(const RayHitRecord& h, glm::vec3 dir) const;
  // The same in two steps: what camera.depth stores, and the point from it.
  HitSurface hit_surface(const RayHitRecord& h, glm::vec3 dir) const;
  static SurfacePoint surface_point(const HitSurface& s);
  // The same written field by field into sp, `pixel` included: building it
  // on the stack and copying it cost a store-forwarding stall per pixel (the
  // copy's 64-byte loads read the fields' narrower stores).
  static void set_surface_point(const HitSurface& s, int64_t pixel, SurfacePoint& sp);
  // Which lights need S_l at sp (kd != 0 and the light in front, θ = 1);
  // need[l] = 1 for those. Returns how many.
  int lights_needed(const SurfacePoint& sp, uint8_t* need) const;
  // The shadow ray of `rt` from a surface point to light `light`: the
  // transmittance S_l (0 behind an opaque surface, else the product of kt).
  float shadow_ray(const SurfacePoint& sp, int light, RayCounters& rc) const;

  const Scene& scene() const { return scene_; }
  const ObjectShading* shading() const { return shading_.data(); }
  const EmbreeKernel& kernel() const { return k_; }

 private:
  const Scene& scene_;
  const EmbreeKernel& k_;
  const LightVisibility* vis_;
  std::vector<ObjectShading> shading_;  // per object
  bool cosine_in_S_ = false;            // vis_->includes_cosine()
  std::vector<float> front_margin_;     // per light: -vis_->front_margin(l)
};

// Small and called per pixel: inline.
inline void Tracer::set_surface_point(const HitSurface& s, int64_t pixel, SurfacePoint& sp) {
  sp.object = s.object;
  sp.p = s.p, sp.ng = s.ng, sp.n = s.n;
  sp.ngf = std::signbit(s.scale) ? -s.ng : s.ng;
  sp.scale = std::fabs(s.scale);
  sp.pixel = pixel;
}

inline SurfacePoint Tracer::surface_point(const HitSurface& s) {
  SurfacePoint sp;
  set_surface_point(s, -1, sp);
  return sp;
}

inline int Tracer::lights_needed(const SurfacePoint& sp, uint8_t* need) const {
  const bool lit = shading_[sp.object].lit;
  int count = 0;
  for (size_t l = 0; l < scene_.lights.size(); ++l) {
    need[l] = 0;
    if (!lit) continue;
    glm::vec3 L = scene_.lights[l].position - sp.p;
    // front_margin_ is -0 for point lights: the test is then n.L > 0.
    if (glm::dot(sp.n, L) > front_margin_[l]) need[l] = 1, ++count;
  }
  return count;
}

inline glm::vec3 Tracer::local_term(const SurfacePoint& sp, const uint8_t* need,
                                    const float* S) const {
  const ObjectShading& o = shading_[sp.object];
  glm::vec3 color = o.ambient;
  if (cosine_in_S_) {
    // S_l = the mean of cos * T over the light (skipped where exactly 0).
    for (size_t l = 0; l < scene_.lights.size(); ++l)
      if (need[l] && (S[l] > 0.0f || S[l] < 0.0f))
        color += o.kd * scene_.lights[l].intensity * S[l];
    return color;
  }
  for (size_t l = 0; l < scene_.lights.size(); ++l) {
    if (!need[l] || !(S[l] > 0.0f)) continue;
    const PointLight& light = scene_.lights[l];
    float cosine = glm::dot(sp.n, glm::normalize(light.position - sp.p));
    color += o.kd * light.intensity * (cosine * S[l]);
  }
  return color;
}

}  // namespace lmm
