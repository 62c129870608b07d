// Whitted shading (shared/scene-format.md, method `rt`): the local term with
// shadow-ray transmittance S_l, mirror reflection and refraction with total
// internal reflection, recursion to max_depth. How S_l is obtained at a shaded
// point is a policy (LightVisibility): one shadow ray for `rt`, the light-mesh
// interpolation for `lmm`.
#pragma once
#include <cstdint>

#include <glm/vec3.hpp>

#include "core/scene.h"
#include "pipeline/embree_scene.h"

namespace lmm {

// Rays by kind, counted per thread and summed at the end of a stage.
struct RayCounters {
  uint64_t primary = 0, shadow = 0, shadow_transparent = 0, reflection = 0, refraction = 0;
  uint64_t segment = 0;  // light-mesh segment tests V(P, x)
  RayCounters& operator+=(const RayCounters& o) {
    primary += o.primary, shadow += o.shadow, shadow_transparent += o.shadow_transparent;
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
  glm::vec3 p;        // on the triangle, from barycentrics in double
  glm::vec3 ng;       // unit geometric normal from the winding, (v1-v0)x(v2-v0)
  glm::vec3 n;        // unit shading normal, turned to face the incoming ray
  float scale;        // largest |coordinate| of the triangle: sets ray offsets
  uint32_t object, prim;
};

class Tracer;

// S_l at a shaded point: the fraction of light `light` that reaches `sp`.
class LightVisibility {
 public:
  virtual ~LightVisibility() = default;
  virtual float visibility(const Tracer& tracer, const SurfacePoint& sp, int light, int depth,
                           RayCounters& rc) const = 0;
};

class Tracer {
 public:
  Tracer(const Scene& scene, const EmbreeScene& es, const LightVisibility* vis = nullptr);

  // Radiance of a ray (org, dir) at recursion depth `depth` whose closest hit is `h`.
  glm::vec3 shade(glm::vec3 org, glm::vec3 dir, const RayHitRecord& h, int depth,
                  RayCounters& rc) const;
  // Finds the closest hit, then shades it.
  glm::vec3 trace(glm::vec3 org, glm::vec3 dir, int depth, RayCounters& rc) const;

  SurfacePoint surface_point(const RayHitRecord& h, glm::vec3 dir) const;
  // Transmittance from `from` to `to`: 0 if an opaque surface lies between,
  // else the product of kt over the transparent surfaces crossed.
  float transmittance(glm::vec3 from, glm::vec3 to, RayCounters& rc) const;
  // The shadow ray of `rt` from a surface point to light `light`.
  float shadow_ray(const SurfacePoint& sp, int light, RayCounters& rc) const;

  const Scene& scene() const { return scene_; }
  const EmbreeScene& embree() const { return es_; }

 private:
  const Scene& scene_;
  const EmbreeScene& es_;
  const LightVisibility* vis_;
};

}  // namespace lmm
