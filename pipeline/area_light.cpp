// Spherical lights sampled with shadow-ray packets (see area_light.h).
#include "pipeline/area_light.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/ray_offset.h"

namespace lmm {

namespace {

// splitmix64's finaliser: every input bit reaches every output bit.
uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// An orthonormal basis (e1, e2) of the plane normal to the unit vector w,
// continuous except on one half-line (Duff et al. 2017).
void basis(glm::vec3 w, glm::vec3& e1, glm::vec3& e2) {
  const float sign = std::copysign(1.0f, w.z);
  const float a = -1.0f / (sign + w.z);
  const float b = w.x * w.y * a;
  e1 = glm::vec3(1.0f + sign * w.x * w.x * a, sign * b, -sign * w.x);
  e2 = glm::vec3(b, sign + w.y * w.y * a, -w.y);
}

// The R2 sequence's i-th point before its shift: generators 1/g and 1/g^2
// for the plastic number g (x^3 = x + 1), reduced modulo 1 in double so that
// i / g keeps its fraction for large i.
inline void r2_point(int i, float& u, float& v) {
  constexpr double a1 = 1.0 / 1.32471795724474602596, a2 = a1 * a1;
  const double x = i * a1, y = i * a2;
  u = float(x - std::floor(x)), v = float(y - std::floor(y));
}

// Point (u0, v0) of [0,1)^2 shifted by (s0, s1) modulo 1, then the
// concentric map onto the unit disk; branch-free float code, so that a loop
// over 16 samples becomes vector code. The angle is pi/4 times the ratio of
// the smaller coordinate to the larger; its sine and cosine are Taylor
// polynomials on [-pi/4, pi/4] (errors below 3.2e-7 and 2.5e-8; libm's
// sincos was a third of our share of the time).
inline void disk_point(float u0, float v0, float s0, float s1, float& x, float& y) {
  float u = u0 + s0, v = v0 + s1;
  u = u >= 1.0f ? u - 1.0f : u, v = v >= 1.0f ? v - 1.0f : v;
  const float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
  const bool wide = std::fabs(a) > std::fabs(b);
  const float r = wide ? a : b, num = wide ? b : a;
  const float t = 0.78539816f * (r != 0.0f ? num / r : 0.0f), t2 = t * t;
  const float st = t * (1.0f - t2 * (1.0f / 6 - t2 * (1.0f / 120 - t2 * (1.0f / 5040))));
  const float ct = 1.0f - t2 * (0.5f - t2 * (1.0f / 24 - t2 * (1.0f / 720 - t2 * (1.0f / 40320))));
  // wide: angle t; otherwise pi/2 - t (cosine and sine swap).
  x = r * (wide ? ct : st), y = r * (wide ? st : ct);
}

}  // namespace

glm::vec2 area_disk_sample(int i, int n, float s0, float s1) {
  if (n == 1) return glm::vec2(0.0f);  // one sample: the centre, the point light
  float u, v;
  r2_point(i, u, v);
  glm::vec2 p;
  disk_point(u, v, s0, s1, p.x, p.y);
  return p;
}

glm::vec2 area_sample_shift(glm::vec3 p, int light) {
  uint64_t h = mix64(std::bit_cast<uint32_t>(p.x) | uint64_t(std::bit_cast<uint32_t>(p.y)) << 32);
  h = mix64(h ^ (std::bit_cast<uint32_t>(p.z) | uint64_t(uint32_t(light)) << 32));
  constexpr float k24 = 1.0f / 16777216.0f;  // 24 bits: exact in float, < 1
  return glm::vec2(float(h >> 40) * k24, float((h >> 16) & 0xFFFFFFu) * k24);
}

namespace {

// Shadow rays to a light's sample points, queued lane by lane straight into
// a 16-wide packet and traced when it is full: the lanes of one packet may
// belong to several shading points (a pixel block's), since each lane's
// transmittance depends on its own ray only. Each point's sum gets its lanes
// in sample order, so the sums do not depend on the thread count.
class LaneQueue {
 public:
  LaneQueue(const EmbreeKernel& k, float* sums, RayCounters& rc) : k_(k), sums_(sums), rc_(rc) {}
  ~LaneQueue() { flush(); }
  // A ray from org to q (dist = |q - org| > 0, dir = (q - org) / dist)
  // whose transmittance, times `weight`, goes to point `point`'s sum.
  void push(glm::vec3 org, glm::vec3 dir, float tfar, float weight, int point) {
    const int k = n_;
    r_.org_x[k] = org.x, r_.org_y[k] = org.y, r_.org_z[k] = org.z;
    r_.dir_x[k] = dir.x, r_.dir_y[k] = dir.y, r_.dir_z[k] = dir.z;
    r_.tfar[k] = tfar;
    weight_[k] = weight, point_[k] = point;
    if (++n_ == 16) flush();
  }
  void flush() {
    if (!n_) return;
    alignas(64) int valid[16];
    alignas(64) float T[16];
    for (int k = 0; k < 16; ++k) {
      valid[k] = k < n_ ? -1 : 0;
      r_.tnear[k] = 0.0f, r_.time[k] = 0.0f, r_.mask[k] = 0xFFFFFFFFu, r_.flags[k] = 0;
      if (k < n_) continue;
      // Unused lanes copy lane 0, masked off: Debian's Embree asserts on garbage.
      r_.org_x[k] = r_.org_x[0], r_.org_y[k] = r_.org_y[0], r_.org_z[k] = r_.org_z[0];
      r_.dir_x[k] = r_.dir_x[0], r_.dir_y[k] = r_.dir_y[0], r_.dir_z[k] = r_.dir_z[0];
      r_.tfar[k] = r_.tfar[0];
    }
    // Incoherent: the rays of one point fan out over the light (measured on
    // garden 1024², area:16: 1.8 s with this flag, 2.4 s with the coherent one).
    k_.occluded16(valid, r_, /*see_transparent=*/false, /*coherent=*/false, T);
    for (int k = 0; k < n_; ++k) sums_[point_[k]] += weight_[k] * T[k];
    rc_.area_shadow += uint64_t(n_);
    n_ = 0;
  }

 private:
  const EmbreeKernel& k_;
  float* sums_;
  RayCounters& rc_;
  alignas(64) RTCRay16 r_;
  float weight_[16];
  int point_[16];
  int n_ = 0;
};

// A point light's factor: rt's cosine times rt's transmittance S, the same
// operations as Tracer::local_term, so radius 0 gives rt's bits.
float point_light_term(const SurfacePoint& sp, glm::vec3 light, float S) {
  return glm::dot(sp.n, glm::normalize(light - sp.p)) * S;
}

// Queues point `point`'s N sample rays to light `light` (centre c, radius R).
// Each ray's weight is the cosine of its own direction with the normal. The
// samples are made 16 at a time in vector loops, then queued one by one.
void queue_samples(LaneQueue& queue, const SurfacePoint& sp, int point, glm::vec3 c, float R,
                   int light, int N, const float* r2u, const float* r2v) {
  const glm::vec3 toc = c - sp.p;
  const float d = glm::length(toc);
  glm::vec3 e1, e2;
  basis(d > 0.0f ? toc / d : sp.n, e1, e2);
  const glm::vec2 shift = area_sample_shift(sp.p, light);
  // The ray origin depends only on the side of the surface the ray leaves,
  // and so does shadow_tfar's margin (taken with max_abs(c) + R, which bounds
  // every sample point's coordinates).
  const glm::vec3 of = offset_origin(sp.p, sp.ng, sp.scale);
  const glm::vec3 ob = offset_origin(sp.p, -sp.ng, sp.scale);
  const float mc = max_abs(c) + R;
  const float gap_f = kOffsetUlps * ulp_of(std::max({max_abs(of), mc, 1e-30f}));
  const float gap_b = kOffsetUlps * ulp_of(std::max({max_abs(ob), mc, 1e-30f}));
  const glm::vec3 p = sp.p, n = sp.n, ng = sp.ng;
  for (int base = 0; base < N; base += 16) {
    const int count = std::min(16, N - base);
    alignas(64) float ox[16], oy[16], oz[16], dx[16], dy[16], dz[16], tfar[16], w[16];
    alignas(64) int ok[16];
    // Past N the table is padded with zeros: those lanes are computed, not queued.
    for (int k = 0; k < 16; ++k) {
      float sx, sy;
      disk_point(r2u[base + k], r2v[base + k], shift.x, shift.y, sx, sy);
      const float qx = c.x + R * (sx * e1.x + sy * e2.x);
      const float qy = c.y + R * (sx * e1.y + sy * e2.y);
      const float qz = c.z + R * (sx * e1.z + sy * e2.z);
      const float lx = qx - p.x, ly = qy - p.y, lz = qz - p.z;
      const bool front = (ng.x * lx + ng.y * ly) + ng.z * lz >= 0.0f;
      ox[k] = front ? of.x : ob.x, oy[k] = front ? of.y : ob.y, oz[k] = front ? of.z : ob.z;
      const float ux = qx - ox[k], uy = qy - oy[k], uz = qz - oz[k];
      const float dist = std::sqrt((ux * ux + uy * uy) + uz * uz);
      const float inv = 1.0f / dist;
      dx[k] = ux * inv, dy[k] = uy * inv, dz[k] = uz * inv;
      tfar[k] = std::max(0.0f, dist - (front ? gap_f : gap_b) - dist * 1e-6f);
      w[k] = (n.x * dx[k] + n.y * dy[k]) + n.z * dz[k];
      // θ = 0 where this part of the light is behind the surface.
      ok[k] = ((n.x * lx + n.y * ly) + n.z * lz > 0.0f) & (dist > 0.0f);
    }
    for (int k = 0; k < count; ++k)
      if (ok[k]) queue.push({ox[k], oy[k], oz[k]}, {dx[k], dy[k], dz[k]}, tfar[k], w[k], point);
  }
}

}  // namespace

AreaLights::AreaLights(const Scene& scene, int samples) : samples_(samples) {
  // One sample is the centre: the point light, traced as rt traces it.
  for (const PointLight& l : scene.lights) radius_.push_back(samples > 1 ? l.radius : 0.0f);
  const size_t padded = (size_t(samples) + 15) / 16 * 16;
  r2u_.assign(padded, 0.0f), r2v_.assign(padded, 0.0f);
  for (int i = 0; i < samples; ++i) r2_point(i, r2u_[size_t(i)], r2v_[size_t(i)]);
}

float AreaLights::sampled(const Tracer& t, const SurfacePoint& sp, int light,
                          RayCounters& rc) const {
  float sum = 0.0f;
  {
    LaneQueue queue(t.kernel(), &sum, rc);
    queue_samples(queue, sp, 0, t.scene().lights[size_t(light)].position, radius_[size_t(light)],
                  light, samples_, r2u_.data(), r2v_.data());
  }
  return sum / float(samples_);
}

void AreaLights::visibility(const Tracer& t, const SurfacePoint& sp, int, const uint8_t* need,
                            float* S, RayCounters& rc) const {
  const auto& lights = t.scene().lights;
  for (size_t l = 0; l < lights.size(); ++l) {
    if (!need[l]) continue;
    S[l] = radius_[l] > 0.0f
               ? sampled(t, sp, int(l), rc)
               : point_light_term(sp, lights[l].position, t.shadow_ray(sp, int(l), rc));
  }
}

void AreaLights::visibility16(const Tracer& t, const SurfacePoint* sp, int n, const uint8_t* need,
                              float* S, RayCounters& rc) const {
  const auto& lights = t.scene().lights;
  const size_t nl = lights.size();
  // The point lights as rt's packets; the others' sample rays of the whole
  // block packed 16 to a packet.
  uint8_t point_need[16 * 64];
  std::vector<uint8_t> big;
  uint8_t* pn = point_need;
  if (size_t(n) * nl > sizeof point_need) big.resize(size_t(n) * nl), pn = big.data();
  bool any_point = false;
  for (int k = 0; k < n; ++k)
    for (size_t l = 0; l < nl; ++l) {
      const size_t i = size_t(k) * nl + l;
      pn[i] = need[i] && !(radius_[l] > 0.0f);
      any_point |= pn[i] != 0;
    }
  if (any_point) t.shadow_rays16(sp, n, pn, S, rc);
  for (size_t l = 0; l < nl; ++l) {
    float sums[16] = {};
    {
      LaneQueue queue(t.kernel(), sums, rc);
      for (int k = 0; k < n; ++k) {
        const size_t i = size_t(k) * nl + l;
        if (!need[i] || pn[i]) continue;
        queue_samples(queue, sp[k], k, lights[l].position, radius_[l], int(l), samples_,
                      r2u_.data(), r2v_.data());
      }
    }
    for (int k = 0; k < n; ++k) {
      const size_t i = size_t(k) * nl + l;
      if (!need[i]) continue;
      S[i] = pn[i] ? point_light_term(sp[k], lights[l].position, S[i]) : sums[k] / float(samples_);
    }
  }
}

}  // namespace lmm
