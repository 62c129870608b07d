// Self-intersection avoidance that scales with the geometry, not one fixed
// epsilon. A hit point is rebuilt from the triangle's vertices and Embree's
// barycentrics in double, so it lies on the plane up to the final rounding to
// float; Embree's float intersection test then errs by a few ulps of the
// triangle's coordinates. We move the origin off the plane, along the
// geometric normal, by kOffsetUlps ulps of the largest vertex coordinate and
// round each component away from the surface. At 1e5 from the origin that is
// ~0.03 units (float spacing there is 0.0078); at a 1e-3 scale ~5e-10.
// Measured on tests/test_rt_robust.cpp: no offset at all gives acne
// everywhere; 1 to 16 ulps pass the analytic tests; a larger offset moves
// contact shadows and reflections more (pixels differing from the untranslated
// image at 1e5: 0.35% at 1 ulp, 0.8% at 4, 1.3% at 8, 3.1% at 16). 4 keeps a
// margin for grazing rays.
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <glm/vec3.hpp>
#include <limits>

namespace lmm {

inline constexpr float kOffsetUlps = 4.0f;

// std::nextafter(x, +INFINITY) and (x, -INFINITY), bit for bit, without the
// library call (it is not inlined, and every ray origin takes three).
inline float next_up(float x) {
  if (!(x == x) || x == std::numeric_limits<float>::infinity()) return x;
  if (x == 0.0f) return std::numeric_limits<float>::denorm_min();
  const uint32_t b = std::bit_cast<uint32_t>(x);
  return std::bit_cast<float>(x > 0.0f ? b + 1u : b - 1u);
}
inline float next_down(float x) {
  return -next_up(-x);
}

inline float ulp_of(float m) {
  return next_up(m) - m;
}

inline float max_abs(glm::vec3 v) {
  return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
}

// `scale`: the largest |coordinate| of the hit triangle's vertices and of p.
// `n`: unit geometric normal on the side the new ray leaves to.
inline glm::vec3 offset_origin(glm::vec3 p, glm::vec3 n, float scale) {
  float d = kOffsetUlps * ulp_of(std::max(scale, 1e-30f));
  glm::vec3 q = p + d * n;
  for (int i = 0; i < 3; ++i) {
    if (n[i] > 0)
      q[i] = next_up(q[i]);
    else if (n[i] < 0)
      q[i] = next_down(q[i]);
  }
  return q;
}

// Length of a shadow segment from `o` to a light at `l`, shortened so that a
// surface through the light itself does not count as an occluder.
inline float shadow_tfar(glm::vec3 o, glm::vec3 l, float dist) {
  float m = std::max(max_abs(o), max_abs(l));
  return std::max(0.0f, dist - kOffsetUlps * ulp_of(std::max(m, 1e-30f)) - dist * 1e-6f);
}

}  // namespace lmm
