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

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) {
  return glm::dot(ng, dir) >= 0.0f ? ng : -ng;
}

}  // namespace

glm::vec2 area_disk_sample(int i, int n, float s0, float s1) {
  if (n == 1) return glm::vec2(0.0f);  // one sample: the centre, the point light
  // R2: generators 1/g and 1/g^2 for the plastic number g (x^3 = x + 1).
  constexpr double g = 1.32471795724474602596;
  double u = s0 + i / g, v = s1 + i / (g * g);
  u -= std::floor(u), v -= std::floor(v);
  // Concentric map of [0,1)^2 onto the unit disk.
  const double a = 2.0 * u - 1.0, b = 2.0 * v - 1.0;
  if (a == 0.0 && b == 0.0) return glm::vec2(0.0f);
  constexpr double quarter_pi = 0.78539816339744830962;
  double r, phi;
  if (std::fabs(a) > std::fabs(b))
    r = a, phi = quarter_pi * (b / a);
  else
    r = b, phi = 2.0 * quarter_pi - quarter_pi * (a / b);
  return glm::vec2(float(r * std::cos(phi)), float(r * std::sin(phi)));
}

glm::vec2 area_sample_shift(glm::vec3 p, int light) {
  uint64_t h = mix64(std::bit_cast<uint32_t>(p.x) | uint64_t(std::bit_cast<uint32_t>(p.y)) << 32);
  h = mix64(h ^ (std::bit_cast<uint32_t>(p.z) | uint64_t(uint32_t(light)) << 32));
  constexpr float k24 = 1.0f / 16777216.0f;  // 24 bits: exact in float, < 1
  return glm::vec2(float(h >> 40) * k24, float((h >> 16) & 0xFFFFFFu) * k24);
}

namespace {

// Shadow rays to a light's sample points, queued lane by lane and traced 16
// at a time: the lanes of one packet may belong to several shading points (a
// pixel block's), since each lane's transmittance depends on its own ray
// only. Each point's sum gets its lanes in sample order, so the sums are the
// same bits however the lanes are packed.
class LaneQueue {
 public:
  LaneQueue(const EmbreeKernel& k, float* sums, RayCounters& rc) : k_(k), sums_(sums), rc_(rc) {}
  ~LaneQueue() { flush(); }
  void push(glm::vec3 org, glm::vec3 q, float cosine, int point) {
    org_[n_] = org, q_[n_] = q, cos_[n_] = cosine, point_[n_] = point;
    if (++n_ == 16) flush();
  }
  void flush() {
    if (!n_) return;
    alignas(64) int valid[16];
    alignas(64) RTCRay16 r;
    alignas(64) float T[16];
    for (int k = 0; k < 16; ++k) {
      // Unused lanes copy lane 0, masked off: Debian's Embree asserts on garbage.
      const int j = k < n_ ? k : 0;
      valid[k] = k < n_ ? -1 : 0;
      glm::vec3 dir = q_[j] - org_[j];
      const float dist = glm::length(dir);
      dir /= dist;
      r.org_x[k] = org_[j].x, r.org_y[k] = org_[j].y, r.org_z[k] = org_[j].z;
      r.dir_x[k] = dir.x, r.dir_y[k] = dir.y, r.dir_z[k] = dir.z;
      r.tnear[k] = 0.0f, r.tfar[k] = shadow_tfar(org_[j], q_[j], dist), r.time[k] = 0.0f;
      r.mask[k] = 0xFFFFFFFFu, r.flags[k] = 0;
    }
    k_.occluded16(valid, r, /*see_transparent=*/false, /*coherent=*/true, T);
    for (int k = 0; k < n_; ++k) sums_[point_[k]] += cos_[k] * T[k];
    rc_.area_shadow += uint64_t(n_);
    n_ = 0;
  }

 private:
  const EmbreeKernel& k_;
  float* sums_;
  RayCounters& rc_;
  glm::vec3 org_[16], q_[16];
  float cos_[16];
  int point_[16];
  int n_ = 0;
};

// Queues point `point`'s N sample rays to light `light` (centre c, radius R).
void queue_samples(LaneQueue& queue, const SurfacePoint& sp, int point, glm::vec3 c, float R,
                   int light, int N) {
  const glm::vec3 toc = c - sp.p;
  const float d = glm::length(toc);
  glm::vec3 e1, e2;
  basis(d > 0.0f ? toc / d : sp.n, e1, e2);
  const glm::vec2 shift = area_sample_shift(sp.p, light);
  for (int i = 0; i < N; ++i) {
    const glm::vec2 s = area_disk_sample(i, N, shift.x, shift.y);
    const glm::vec3 q = c + R * (s.x * e1 + s.y * e2);
    const glm::vec3 L = q - sp.p;
    if (!(glm::dot(sp.n, L) > 0.0f)) continue;  // θ = 0: this part of the light is behind
    const glm::vec3 org = offset_origin(sp.p, side(sp.ng, L), sp.scale);
    if (!(glm::length(q - org) > 0.0f)) continue;
    queue.push(org, q, glm::dot(sp.n, glm::normalize(L)), point);
  }
}

}  // namespace

AreaLights::AreaLights(const Scene& scene, int samples) : samples_(samples) {
  // One sample is the centre: the point light, traced as rt traces it.
  for (const PointLight& l : scene.lights) radius_.push_back(samples > 1 ? l.radius : 0.0f);
}

float AreaLights::sampled(const Tracer& t, const SurfacePoint& sp, int light,
                          RayCounters& rc) const {
  float sum = 0.0f;
  {
    LaneQueue queue(t.kernel(), &sum, rc);
    queue_samples(queue, sp, 0, t.scene().lights[size_t(light)].position, radius_[size_t(light)],
                  light, samples_);
  }
  return sum / float(samples_);
}

void AreaLights::visibility(const Tracer& t, const SurfacePoint& sp, int, const uint8_t* need,
                            float* S, RayCounters& rc) const {
  const auto& lights = t.scene().lights;
  for (size_t l = 0; l < lights.size(); ++l) {
    if (!need[l]) continue;
    if (radius_[l] > 0.0f) {
      S[l] = sampled(t, sp, int(l), rc);
    } else {
      // A point: rt's shadow ray times rt's cosine, the same operations.
      const float cosine = glm::dot(sp.n, glm::normalize(lights[l].position - sp.p));
      S[l] = cosine * t.shadow_ray(sp, int(l), rc);
    }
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
    bool any = false;
    {
      LaneQueue queue(t.kernel(), sums, rc);
      for (int k = 0; k < n; ++k) {
        const size_t i = size_t(k) * nl + l;
        if (!need[i] || pn[i]) continue;
        queue_samples(queue, sp[k], k, lights[l].position, radius_[l], int(l), samples_);
        any = true;
      }
    }
    for (int k = 0; k < n; ++k) {
      const size_t i = size_t(k) * nl + l;
      if (!need[i]) continue;
      if (pn[i])
        S[i] = glm::dot(sp[k].n, glm::normalize(lights[l].position - sp[k].p)) * S[i];
      else if (any)
        S[i] = sums[k] / float(samples_);
    }
  }
}

}  // namespace lmm
